"""The operator station: the system's web GUI and control interface, over rosbridge v2.

Modules (the composition root is :mod:`apprentice.app.station`):

``rosbridge``  the rosbridge v2 server: bus topics and services as JSON over WebSocket
``messages``   the station's own topics (telemetry, paths, logs, status, the hand, the voice)
``telemetry``  the tool, its speed, glue used and the learned paths, for the graphs
``camera``     MuJoCo offscreen pictures of the cell, JPEG-encoded, streamed as MJPEG
``hand``       teaching by dragging the glue head: a hand force on the compliant arm at 50 Hz
``control``    units, live parameters, log relay, topic rates (the ``/control`` page)
``voice``      the browser's recordings to the recogniser, the robot's prompts to speech
``web``        the FastAPI face: the pages, the camera stream, speech in and out

The writing endpoints take the user's token, the one the knowledge base's REST face takes:
:func:`apprentice.auth.load_or_create_token` (``$APPRENTICE_HOME/token``, mode 0600).
"""

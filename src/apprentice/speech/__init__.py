"""Speech: recognition with n-best lists, their correction, speaker enrolment and synthesis.

pocketsphinx recognises (``asr``), a statistical corrector repairs the n-best list
(``correction``), the result is snapped onto the domain (``snap``) and understood by the NLU
(``pipeline``); espeak-ng speaks (``tts``); the microphone and loudspeaker are ``microphone``,
``device`` and ``duplex``; ``chat_io`` gives the chat its spoken input and output. See
``docs/speech.md``. Submodules are imported directly; nothing is loaded here.
"""

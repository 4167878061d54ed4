"""The dialogue side of the apprentice: NLU, dialogue manager, NLG and the chat front end."""

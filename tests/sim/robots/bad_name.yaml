# Refused: a name is one word (it goes into event lines).
name: my robot

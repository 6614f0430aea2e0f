# Refused: slip is a number (m per sqrt(m)).
noise: {slip: lots}

"""How close a number must come to the paper's to agree with it: the 95 % interval and the
paper's '~' and '≃', shared by the claims at both frequencies and those on the model's variants."""

from __future__ import annotations

Z95 = 1.96
"""A 95 % interval is this many errors either side."""
ABOUT = 1.0
"""The paper's '~' on an acceleration (it quotes A_gamma/g to one digit, '~6'): a found crossing
agrees with a quoted one when they differ by less than this plus two errors (95 %)."""
K_ABOUT = 0.25
"""The paper's '≃' on an exponent read off a log-log plot (k ≃ −2 against the IBBM's −1): a fitted
exponent agrees when its 95 % interval reaches within this of the quoted one."""

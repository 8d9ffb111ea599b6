"""Plant shells: loops, lockstep, run folders."""

"""Preloaded in the forkserver only: run processes ignore SIGINT.

Ctrl-C reaches the whole foreground process group, run processes included, but stopping them is
the study's job (isolation.stop_all kills them and removes their half-made folders). CPython's
forkserver gives each child the SIGINT handler in place when it began serving. The child's entry
point (steps.execute.child_main) ignores the signal too, but a Ctrl-C in the milliseconds before
it runs used to raise KeyboardInterrupt in the child's bootstrap and print a traceback over the
study's one-line message; ignoring it here, before the server starts serving, closes that gap.
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)

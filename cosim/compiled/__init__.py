"""The compiled engine: a diagram's run loop generated as one function (blocks traced into it)
and translated to C; its results are the interpreter's (:mod:`cosim.engine.master`) bit for
bit."""

"""The compiled engine: a diagram's run loop generated as one function (blocks traced into it)
and translated to C; its results are the interpreter's (:mod:`cosim.engine.master`) bit for
bit. Importing this package plugs it into the master (:func:`cosim.engine.master.use_compiler`);
the master imports it by name on its first compiled run."""

from cosim.compiled.generator import generate
from cosim.engine.master import use_compiler

use_compiler(generate)

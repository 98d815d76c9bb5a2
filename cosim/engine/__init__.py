"""The engine: the block interface and its maths vocabulary, the registry of block types,
diagrams (wiring checked, feedthrough graph, algebraic loops), the schedule and the fixed-step
master algorithm that is the reference semantics of every faster engine."""

"""A pythonfmu co-simulation FMU for tests/fmi.rs: x' = -a x + u by explicit Euler over each
communication step, x(0) = 1."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class decay(Fmi2Slave):
    author = "blocksim tests"
    description = "first-order decay with an input, in Python"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.a = 1.5
        self.u = 0.0
        self.x = 1.0
        self.register_variable(Real("a", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("x", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.x += step_size * (-self.a * self.x + self.u)
        return True

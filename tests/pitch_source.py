"""The paper's pure pitch as a co-simulation FMU (pythonfmu): a source to connect the psu6 FMUs
to in co-simulation engines. Its outputs after a step are those at the step's end."""

import math

from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real


class PitchSource(Fmi2Slave):
    """The paper's pure pitch: beta = A sin(2 pi f t), with its rate and acceleration."""

    author = "psu6"
    description = "pitch command with rate and acceleration"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.amplitude = math.radians(10.0)
        self.frequency = 1.0
        self.time = 0.0
        self.pitch = 0.0
        self.pitch_dot = 0.0
        self.pitch_ddot = 0.0
        self.register_variable(Real("amplitude", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("frequency", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        for name in ("pitch", "pitch_dot", "pitch_ddot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self._evaluate(0.0)

    def _evaluate(self, t):
        w = 2.0 * math.pi * self.frequency
        self.pitch = self.amplitude * math.sin(w * t)
        self.pitch_dot = self.amplitude * w * math.cos(w * t)
        self.pitch_ddot = -self.amplitude * w * w * math.sin(w * t)

    def exit_initialization_mode(self):
        self._evaluate(0.0)

    def do_step(self, current_time, step_size):
        self._evaluate(current_time + step_size)
        return True

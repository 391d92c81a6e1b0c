"""Feel domains: the same terrain can feel different from one place to another (issue 12: wet,
softer lawn; packed, harder dirt). A world's optional `feel` section applies to every terrain of
the world, a region's `feel` section to that region only (after the world's); both change the
terrain's Feel (config/terrains.yaml) and never its look or label. Keys (all optional):

  vibration_gain       x rms of every vibration band
  vibration_frequency  x centre frequency and bandwidth of every vibration band
  impulse_rate         x impacts per metre
  impulse_gain         x impact amplitude
  unevenness           x low-frequency roll/pitch
  compliance           + softness (the result is clipped to [0, 1])
  sinkage              x foot penetration (mean and std)
  resistance           x vegetation effort on the legs
  slip                 x foot slip
  drag                 x speed lost
"""
import dataclasses

from .terrain import Feel

# Upper bounds of the terrain library's own ranges (terrain._feel), kept after scaling.
_LIMITS = dict(impulse_rate=100.0, impulse_gain=100.0, unevenness=0.5, sinkage_mean=0.5, sinkage_std=0.5,
               resistance=100.0, slip=0.5, drag=0.9)


@dataclasses.dataclass(frozen=True)
class FeelShift:
    vibration_gain: float = 1.0
    vibration_frequency: float = 1.0
    impulse_rate: float = 1.0
    impulse_gain: float = 1.0
    unevenness: float = 1.0
    compliance: float = 0.0
    sinkage: float = 1.0
    resistance: float = 1.0
    slip: float = 1.0
    drag: float = 1.0

    @classmethod
    def parse(cls, section):
        """From a world file's (or region's) `feel` Section; errors name the file and key."""
        scale = dict(lo=0.0, hi=10.0)
        s = cls(vibration_gain=section.number("vibration_gain", 1.0, **scale),
                vibration_frequency=section.number("vibration_frequency", 1.0, lo=0.1, hi=10.0),
                impulse_rate=section.number("impulse_rate", 1.0, **scale),
                impulse_gain=section.number("impulse_gain", 1.0, **scale),
                unevenness=section.number("unevenness", 1.0, **scale),
                compliance=section.number("compliance", 0.0, lo=-1.0, hi=1.0),
                sinkage=section.number("sinkage", 1.0, **scale),
                resistance=section.number("resistance", 1.0, **scale),
                slip=section.number("slip", 1.0, **scale),
                drag=section.number("drag", 1.0, **scale))
        section.reject_unknown()
        return s

    @property
    def identity(self):
        return self == FeelShift()

    def then(self, other: "FeelShift") -> "FeelShift":
        """This shift followed by `other` (the world's, then a region's)."""
        mult = {f.name: getattr(self, f.name) * getattr(other, f.name) for f in dataclasses.fields(self)
                if f.name != "compliance"}
        return FeelShift(compliance=self.compliance + other.compliance, **mult)

    def apply(self, feel: Feel) -> Feel:
        if self.identity:
            return feel
        f = self.vibration_frequency
        bands = tuple((f0 * f, bw * f, rms * self.vibration_gain) for f0, bw, rms in feel.vibration)
        values = dict(
            vibration=bands,
            impulse_rate=feel.impulse_rate * self.impulse_rate,
            impulse_gain=feel.impulse_gain * self.impulse_gain,
            unevenness=feel.unevenness * self.unevenness,
            compliance=min(1.0, max(0.0, feel.compliance + self.compliance)),
            sinkage_mean=feel.sinkage_mean * self.sinkage,
            sinkage_std=feel.sinkage_std * self.sinkage,
            resistance=feel.resistance * self.resistance,
            slip=feel.slip * self.slip,
            drag=feel.drag * self.drag,
        )
        for key, hi in _LIMITS.items():
            values[key] = min(values[key], hi)
        return dataclasses.replace(feel, **values)

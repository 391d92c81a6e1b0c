"""Appearance domains: a world can shift how its terrains look without changing what they are
(issue 12: held-out worlds that look new, not only new instances of one look). A world's optional
`appearance` section (config/worlds/README in the comments of a shifted world, and the README's
"Worlds, terrains, robots") changes every terrain's palette and element size and the light on the
ground; a `base:` world file gives the layout, so a shifted environment has exactly its base's
labels. The feel of the terrains is unchanged."""
import dataclasses

import cv2
import numpy as np


@dataclasses.dataclass
class AppearanceShift:
    hue_deg: float = 0.0              # rotation of every terrain's palette hue (deg)
    saturation: float = 1.0           # palette saturation gain
    brightness: float = 1.0           # palette value gain
    element_scale: float = 1.0        # multiplier of every terrain's element size (slab, blade, pebble...)
    detail_photos: bool = True        # false: no skimage detail layer on any terrain
    wetness: float = 0.0              # 0 dry .. 1 soaked: darker, more saturated, a patchy specular sheen
    colour_temperature: float = 6500.0  # K of the light on the ground (6500 neutral, lower warmer)
    exposure_ev: float = 0.0          # camera exposure, stops: the whole image x 2^ev, highlights clipped
    grass_length: float = 1.0         # multiplier of the blade size of grass-like (`blades`) terrains only
    sun_elevation_deg: float = 50.0   # deg: lower sun, longer tree shadows and less direct light (50 = as drawn)

    KEYS = ("hue_deg", "saturation", "brightness", "element_scale", "detail_photos", "wetness", "colour_temperature",
            "exposure_ev", "grass_length", "sun_elevation_deg")
    REFERENCE_ELEVATION = 50.0  # deg: the sun every world's shadows and light are drawn for
    SKY_LIGHT = 0.35            # share of the light that does not come straight from the sun at the reference

    @classmethod
    def parse(cls, section):
        """From a world file's `appearance` Section (errors name the file and key)."""
        a = cls(hue_deg=section.number("hue_deg", 0.0, lo=-180.0, hi=180.0),
                saturation=section.number("saturation", 1.0, lo=0.0, hi=3.0),
                brightness=section.number("brightness", 1.0, lo=0.2, hi=3.0),
                element_scale=section.number("element_scale", 1.0, lo=0.25, hi=4.0),
                detail_photos=section.boolean("detail_photos", True),
                wetness=section.number("wetness", 0.0, lo=0.0, hi=1.0),
                colour_temperature=section.number("colour_temperature", 6500.0, lo=2000.0, hi=12000.0),
                exposure_ev=section.number("exposure_ev", 0.0, lo=-3.0, hi=3.0),
                grass_length=section.number("grass_length", 1.0, lo=0.25, hi=4.0),
                sun_elevation_deg=section.number("sun_elevation_deg", cls.REFERENCE_ELEVATION, lo=5.0, hi=90.0))
        section.reject_unknown()
        return a

    @property
    def identity(self):
        return self == AppearanceShift()

    def terrain_appearance(self, appearance):
        """A terrain's appearance mapping under this shift (the library's is left alone)."""
        if self.identity:
            return appearance
        out = dict(appearance)
        recolour = (self.hue_deg, self.saturation, self.brightness) != (0.0, 1.0, 1.0)
        for key in ("colors", "mortar") if recolour else ():  # (the HSV round trip is not lossless)
            if key in out:
                out[key] = self._shift_colours(out[key] if key == "colors" else [out[key]])
                if key == "mortar":
                    out[key] = out[key][0]
        out["scale"] = float(appearance["scale"]) * self.element_scale
        if appearance.get("pattern") == "blades":
            out["scale"] *= self.grass_length
        if not self.detail_photos:
            out.pop("image", None)
            out.pop("image_weight", None)
        return out

    def _shift_colours(self, colours):
        bgr = np.clip(np.asarray(colours, np.float32), 0, 255).reshape(1, -1, 3).astype(np.uint8)
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV_FULL).astype(np.float32)
        hsv[..., 0] = (hsv[..., 0] + self.hue_deg * 256.0 / 360.0) % 256.0
        hsv[..., 1] = np.clip(hsv[..., 1] * self.saturation, 0, 255)
        hsv[..., 2] = np.clip(hsv[..., 2] * self.brightness, 0, 255)
        back = cv2.cvtColor(np.round(hsv).astype(np.uint8), cv2.COLOR_HSV2BGR_FULL).reshape(-1, 3)
        return back.astype(int).tolist()

    def shadows(self, density, depth):
        """(density, depth) of the static tree shadows under this sun: a lower sun casts longer shadows
        (their area grows with 1 / tan(elevation)) and lights the ground less directly, so the shadows
        are shallower (the direct share of the light, sin(elevation), against a constant sky light)."""
        if self.sun_elevation_deg == self.REFERENCE_ELEVATION:
            return density, depth
        e, r = np.radians(self.sun_elevation_deg), np.radians(self.REFERENCE_ELEVATION)
        area = np.tan(r) / max(np.tan(e), 1e-3)
        direct = lambda a: (1.0 - self.SKY_LIGHT) * np.sin(a) / self._sunlit(a)
        return np.minimum(0.95, density * area).astype(np.float32), float(depth * direct(e) / direct(r))

    def _sunlit(self, elevation):
        """Light on sunlit ground at `elevation` (rad): the direct share, sin(elevation), plus the sky's."""
        return (1.0 - self.SKY_LIGHT) * np.sin(elevation) + self.SKY_LIGHT

    def sun_gain(self):
        """Brightness of the sunlit ground relative to the reference sun."""
        return float(self._sunlit(np.radians(self.sun_elevation_deg)) / self._sunlit(np.radians(self.REFERENCE_ELEVATION)))

    def light(self, image, rng):
        """The light on the ground (colour temperature) and wetness, applied to a uint8 BGR texture."""
        if (self.wetness == 0.0 and self.colour_temperature == 6500.0 and self.exposure_ev == 0.0
                and self.sun_elevation_deg == self.REFERENCE_ELEVATION):
            return image
        img = image.astype(np.float32)
        if self.wetness > 0.0:
            w = self.wetness
            grey = img.mean(axis=2, keepdims=True)
            img = grey + (img - grey) * (1.0 + 0.4 * w)  # wet surfaces are more saturated ...
            img *= 1.0 - 0.35 * w  # ... and darker
            # ... with a sheen where water stands: low-frequency patches blended toward the sky's grey.
            h, w_px = img.shape[:2]
            small = rng.random((max(2, h // 64), max(2, w_px // 64))).astype(np.float32)
            sheen = cv2.resize(small, (w_px, h), interpolation=cv2.INTER_CUBIC)
            sheen = np.clip((sheen - 0.7) * 3.0, 0.0, 1.0) * 0.35 * w
            img = img * (1.0 - sheen[..., None]) + 200.0 * sheen[..., None]
        if self.colour_temperature != 6500.0:
            # A first-order white balance: warmer light (lower K) raises red and lowers blue.
            t = (6500.0 - self.colour_temperature) / 2500.0
            img *= np.array([1.0 - 0.12 * t, 1.0, 1.0 + 0.10 * t], np.float32)  # B, G, R gains
        if self.sun_elevation_deg != self.REFERENCE_ELEVATION:
            img *= np.float32(self.sun_gain())
        if self.exposure_ev != 0.0:
            img *= np.float32(2.0 ** self.exposure_ev)  # the camera's exposure: everything, then clipped
        return np.clip(img, 0, 255).astype(np.uint8)

"""Physical parameters per cloth the parser knows, each with where its value comes from.

Units: areal density in g/m^2; membrane (tensile and shear) stiffness in N/m (force per unit width per unit
strain, the Kawabata/Style3D convention); bending rigidity in micro-newton metres (uN m = 1e-6 N m^2/m; 1 gf cm^2/cm
of Kawabata's KES-FB2 is 98.07 uN m); friction is the Coulomb coefficient of the fabric on skin.

Where the numbers come from (ranges, then the value we picked inside them):
- Areal density: trade weights (silk by momme, 1 mm = 4.306 g/m^2; denim by oz/yd^2, 1 oz/yd^2 = 33.9 g/m^2;
  shirting, jersey, suiting and garment leather by their usual g/m^2 classes).
- Bending rigidity and shear: Kawabata's KES-F surveys of apparel fabrics (Kawabata & Niwa, J. Text. Inst. 80,
  1989, "Fabric performance in clothing and clothing manufacture"; Hu & Chan, Text. Res. J. 68(1), 1998, 57-64,
  who relate them to the Cusick drape coefficient), B in gf cm^2/cm: chiffon/silk 0.005-0.03, knits 0.02-0.05,
  shirting cotton 0.05-0.15, wool suiting 0.08-0.2, linen 0.15-0.3, denim 0.5-2, garment leather 2-10.
- Tensile and shear stiffness: numerical, not measured (``MEMBRANE_N_M_PER_KG_M2``): proportional to the weight,
  the weft a little softer than the warp (knits much softer), shear a tenth of the warp.
- Friction on skin: fabric-skin coefficients of 0.2-0.6 (Gerhardt et al., Tribology Letters 30, 2008).
- Cusick drape coefficient ranges (what ``cusick_range_pct`` holds; BS 5058 / ISO 9073-9 geometry): broad bands
  for each kind of fabric as reported in the drape literature (Cusick, J. Text. Inst. 59, 1968, 253-260; Hu & Chan
  1998; Kenkare & May-Plumlee, JTATM 4(3), 2005): chiffon and silk dress fabrics drape low (15-45%), knits and
  satins 20-55%, shirting cotton 45-75%, wool suiting 40-70%, linen 50-80%, denim 60-90%, leather 75-98%.
  These are bands, not one table's rows: a simulated fabric passes when it lands inside its band.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.errors import InvalidInput

GF_CM2_PER_CM_IN_UNM = 98.0665
"""One Kawabata bending-rigidity unit (gf cm^2/cm) in micro-newton metres."""


@dataclass(frozen=True)
class Fabric:
    name: str
    areal_density_g_m2: float
    stretch_warp_n_m: float
    stretch_weft_n_m: float
    shear_n_m: float
    bending_warp_unm: float
    bending_weft_unm: float
    friction: float
    thickness_m: float
    cusick_range_pct: tuple[float, float]
    """Published band of the Cusick drape coefficient for this kind of fabric (see the module's sources)."""
    source: str
    """Where this fabric's own values come from (trade weight and the KES class used)."""

    @property
    def areal_density_kg_m2(self) -> float:
        return self.areal_density_g_m2 * 1e-3

    def bending_n_m(self) -> tuple[float, float]:
        """(warp, weft) bending rigidity in N m."""
        return self.bending_warp_unm * 1e-6, self.bending_weft_unm * 1e-6


def _kes(b_gf_cm: float) -> float:
    return b_gf_cm * GF_CM2_PER_CM_IN_UNM


MEMBRANE_N_M_PER_KG_M2 = 250.0
"""Warp stretch stiffness per unit areal density: a 0.5 m drop of any fabric under its own weight then strains it
by g * 0.5 m / 250 = 2%. Real woven fabrics are 10-50x stiffer in tension, but a drape is governed by bending and
weight once the cloth barely stretches, and a projective-dynamics solver on 2 cores converges within its few
iterations per step only when the membrane is not much stiffer than the mass term (cloth that never falls)."""


def _fabric(name, density_g_m2, weft_ratio, bending_warp_gf_cm, bending_weft_gf_cm, friction, thickness_mm,
            cusick_range, source) -> Fabric:
    warp_n_m = MEMBRANE_N_M_PER_KG_M2 * density_g_m2 * 1e-3
    return Fabric(name, density_g_m2, warp_n_m, weft_ratio * warp_n_m, 0.1 * warp_n_m, _kes(bending_warp_gf_cm),
                  _kes(bending_weft_gf_cm), friction, thickness_mm * 1e-3, cusick_range, source)


FABRICS: dict[str, Fabric] = {
    f.name: f
    for f in (
        # name, g/m^2, weft/warp stretch, KES B warp / weft (gf cm^2/cm), friction, mm, Cusick band %, source
        _fabric("chiffon", 40, 0.8, 0.005, 0.004, 0.25, 0.15, (15, 40),
                "polyester/silk chiffon 30-50 g/m^2; KES B of sheer fabrics ~0.005-0.01"),
        _fabric("silk", 70, 0.8, 0.010, 0.008, 0.25, 0.2, (20, 45),
                "16 momme silk (69 g/m^2); KES B of silk dress fabrics 0.01-0.03"),
        _fabric("satin", 100, 0.7, 0.025, 0.015, 0.22, 0.25, (25, 55),
                "dress satin 90-120 g/m^2; KES B 0.02-0.05, warp-faced so stiffer along the warp"),
        _fabric("lace", 80, 0.8, 0.02, 0.02, 0.3, 0.4, (20, 50),
                "lace 60-100 g/m^2, open structure; KES B of knitted laces ~0.02"),
        _fabric("knit", 170, 0.6, 0.035, 0.025, 0.4, 0.6, (20, 50),
                "cotton single jersey 150-190 g/m^2; KES B of plain knits 0.02-0.05"),
        _fabric("polyester", 120, 0.8, 0.04, 0.035, 0.3, 0.25, (30, 60),
                "plain-woven polyester dress fabric 100-140 g/m^2; KES B 0.04-0.08"),
        _fabric("velvet", 250, 0.8, 0.12, 0.1, 0.45, 1.2, (35, 65),
                "velvet 220-300 g/m^2; pile fabrics' KES B ~0.1"),
        _fabric("cotton", 130, 0.8, 0.12, 0.09, 0.4, 0.3, (45, 75),
                "cotton poplin/shirting 110-140 g/m^2; KES B of shirting 0.05-0.15"),
        _fabric("wool", 240, 0.8, 0.16, 0.13, 0.45, 0.6, (40, 70),
                "wool suiting 200-280 g/m^2; KES B of suiting 0.08-0.2"),
        _fabric("linen", 180, 0.8, 0.2, 0.16, 0.4, 0.35, (50, 80),
                "linen 150-200 g/m^2; KES B 0.15-0.3"),
        _fabric("fleece", 260, 0.7, 0.25, 0.2, 0.5, 2.5, (45, 80),
                "polyester fleece 200-300 g/m^2; thick, soft-bending knits, KES B ~0.2"),
        _fabric("corduroy", 300, 0.8, 0.45, 0.35, 0.45, 1.0, (55, 85),
                "corduroy 250-350 g/m^2; KES B of pile twills 0.3-0.6"),
        _fabric("denim", 400, 0.8, 1.0, 0.8, 0.45, 0.7, (60, 90),
                "12 oz/yd^2 denim (407 g/m^2); KES B of denim 0.5-2"),
        _fabric("leather", 700, 0.9, 4.0, 3.5, 0.5, 1.0, (75, 98),
                "garment leather 0.8-1.2 mm, 600-900 g/m^2; bending 2-10 gf cm^2/cm"),
    )
}

DEFAULT_FABRIC = "cotton"


def fabric_for(material: str | None) -> Fabric:
    """The fabric of a parsed material (``spec.json``'s ``material``); cotton when none was named."""
    name = material or DEFAULT_FABRIC
    if name not in FABRICS:
        raise InvalidInput(f"material: no fabric parameters for {name!r}; known: {', '.join(FABRICS)}", field="material")
    return FABRICS[name]

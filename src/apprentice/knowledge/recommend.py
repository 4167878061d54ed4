"""Recommended process values, as SPARQL over the ontology's process profiles.

A :class:`ap:ProcessProfile` gives, for one glue type and optionally one material, the admissible
range and the recommended value of the speed (and, for point gluing, of the point spacing). The
profile for the workpiece's material wins over the generic one of the glue type.

>>> from apprentice.knowledge.store import KnowledgeBase
>>> kb = KnowledgeBase.in_memory()
>>> [(r.parameter, r.value) for r in recommend(kb, "point")]
[('speed_mm_s', 20.0), ('point_spacing_mm', 8.0)]
>>> recommend(kb, "continuous", figurine="figurine_one")[0].value   # the bear is wooden
20.0
"""

from __future__ import annotations

from typing import Any

from apprentice.knowledge.store import KnowledgeBase, term
from apprentice.messages import GlueType, Recommendation

__all__ = ["PROFILE_QUERY", "profile", "recommend"]

#: the SPARQL behind :func:`profile`; ``%(glue)s`` and ``%(material)s`` are SPARQL string literals
PROFILE_QUERY = """
SELECT ?profile ?material ?minSpeed ?maxSpeed ?speed ?minSpacing ?maxSpacing ?spacing WHERE {
  ?profile a ap:ProcessProfile ; ap:forGlueType/ap:name %(glue)s ;
           ap:minSpeedMmS ?minSpeed ; ap:maxSpeedMmS ?maxSpeed ; ap:recommendedSpeedMmS ?speed .
  OPTIONAL { ?profile ap:minPointSpacingMm ?minSpacing ; ap:maxPointSpacingMm ?maxSpacing ;
                      ap:recommendedPointSpacingMm ?spacing }
  OPTIONAL { ?profile ap:forMaterial/ap:name ?material }
  FILTER (!BOUND(?material) || ?material = %(material)s)
}
ORDER BY DESC(BOUND(?material))
LIMIT 1
"""


def profile(
    kb: KnowledgeBase,
    glue_type: GlueType,
    *,
    figurine: str | None = None,
    material: str | None = None,
) -> dict[str, Any] | None:
    """The process profile that applies: the material's own if there is one, else the generic one.

    Parameters
    ----------
    kb : KnowledgeBase
    glue_type : {"continuous", "point"}
    figurine : str, optional
        Name or alias of the workpiece; its material is looked up.
    material : str, optional
        The material, if no figurine is given.

    Returns
    -------
    dict or None
        ``{"profile", "material", "minSpeed", "maxSpeed", "speed"}`` plus ``"minSpacing",
        "maxSpacing", "spacing"`` when the profile has spacing values; None if the glue type has
        no profile.

    Raises
    ------
    ValueError
        If ``glue_type`` is not a known glue type.
    """
    if glue_type not in ("continuous", "point"):
        raise ValueError(f"glue_type must be 'continuous' or 'point', got {glue_type!r}")
    if figurine is not None and material is None:
        name = kb.resolve_figurine(figurine)
        material = kb.material(name) if name else None
    found = kb.select(PROFILE_QUERY % {"glue": term(glue_type), "material": term(material or "")})
    return found[0] if found else None


def recommend(
    kb: KnowledgeBase,
    glue_type: GlueType,
    *,
    figurine: str | None = None,
    material: str | None = None,
) -> list[Recommendation]:
    """Recommended speed (and point spacing, for point gluing) for a glue type and workpiece.

    "What speed do you recommend for point gluing?" is ``recommend(kb, "point")[0]``.

    Returns
    -------
    list of Recommendation
        The speed first, then the point spacing if the glue type uses one; empty if the knowledge
        base holds no profile for the glue type.
    """
    p = profile(kb, glue_type, figurine=figurine, material=material)
    if p is None:
        return []
    out = [
        Recommendation(
            parameter="speed_mm_s",
            value=p["speed"],
            unit="mm/s",
            glue_type=glue_type,
            material=p.get("material"),
            minimum=p["minSpeed"],
            maximum=p["maxSpeed"],
        )
    ]
    if glue_type == "point" and "spacing" in p:
        out.append(
            Recommendation(
                parameter="point_spacing_mm",
                value=p["spacing"],
                unit="mm",
                glue_type=glue_type,
                material=p.get("material"),
                minimum=p["minSpacing"],
                maximum=p["maxSpacing"],
            )
        )
    return out

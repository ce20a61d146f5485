"""Cartilage sensitivity study (Li et al.): the original cartilage and four variants, each solved
coupled and uncoupled, compared with the original.

The thickness variants change the layer geometry (:func:`hipocp.contact.pair.thicker`): both
layers ``factor`` times as thick with the femoral subchondral bone and the gaps kept, so the
articular surfaces move out (larger radius and face areas) and every local thickness scales.
A thickness variant is therefore a new surface with its own NLP, and it is not the same as a
modulus variant of equal :math:`K/h` (with the surfaces held, the linear law would only see
:math:`K/h`, so 25 % thicker would be 20 % softer). The modulus variants scale Young's modulus,
an NLP parameter (:meth:`hipocp.nlp.InstantNLP.with_cartilage` reuses the NLP).

Differences are those of :func:`hipocp.results.compare`, taken against the original cartilage
in the same mode: HCF ``max_k |dHCF(k)|_inf / max_k |HCF_ref(k)|``, the largest such ratio over
the major muscle parts (peak above 5 % BW), and the change of peak pressure, maximum contact area
and maximum head translation.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hipocp.contact.foundation import Cartilage
from hipocp.contact.pair import thicker
from hipocp.problem import Problem
from hipocp.results import Results, compare
from hipocp.studies.engine import ResultStore, run_study, solve_cached

MODES = ("coupled", "uncoupled")


@dataclass(frozen=True)
class CartilageVariant:
    """A named change of the cartilage: layer thickness (geometry) and modulus by factors.

    ``femoral_share`` is the femoral layer's share of the combined thickness, which sets how
    far the articular surfaces move (:func:`hipocp.contact.pair.thicker`; 0.5 for the generic
    pair's equal layers).
    """

    name: str
    thickness_factor: float = 1.0
    modulus_factor: float = 1.0
    femoral_share: float = 0.5

    def __post_init__(self):
        if not self.name.isidentifier():
            raise ValueError(f"variant name {self.name!r} must be an identifier")
        for key in ("thickness_factor", "modulus_factor"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"variant {self.name!r}: {key} must be positive, got {value!r}")

    def apply(self, cartilage: Cartilage) -> Cartilage:
        varied = cartilage
        if self.thickness_factor != 1.0:
            varied = thicker(varied, self.thickness_factor, femoral_share=self.femoral_share)
        return replace(
            varied,
            modulus_pa=cartilage.modulus_pa * self.modulus_factor,
            name=f"{cartilage.name} ({self.name})",
        )


#: The variants of Li et al.: 25 % thicker and thinner, 50 % stiffer and softer.
LI_VARIANTS = (
    CartilageVariant("original"),
    CartilageVariant("thicker_25", thickness_factor=1.25),
    CartilageVariant("thinner_25", thickness_factor=0.75),
    CartilageVariant("stiffer_50", modulus_factor=1.5),
    CartilageVariant("softer_50", modulus_factor=0.5),
)


def _solve_variant(problem: Problem, variant: CartilageVariant, mode: str) -> Results:
    """One run (on a worker): the problem with the variant's cartilage, in ``mode``."""
    varied = problem.with_cartilage(variant.apply(problem.cartilage)).with_mode(mode)
    return solve_cached(replace(varied, name=f"{problem.name}_{variant.name}"))


def _differences(res: Results, ref: Results) -> dict:
    cmp = {k.removeprefix("coupled_vs_uncoupled_"): v for k, v in compare(res, ref).items()}
    cmp["muscle_max_diff_name"] = str(cmp["muscle_max_diff_name"])
    u, u_ref = (np.linalg.norm(r.translation_m, axis=1).max() for r in (res, ref))
    return cmp | {"head_translation_diff_pct": float(100 * (u / u_ref - 1))}


@dataclass(frozen=True)
class SensitivityStudy:
    """Results of every (variant, mode) that finished, and the reasons of those that failed."""

    problem_name: str
    base_thickness_m: float
    variants: tuple[CartilageVariant, ...]
    results: dict[tuple[str, str], Results]
    failed: dict[str, str] = field(default_factory=dict)

    def table(self) -> list[dict]:
        """One row per variant and mode: the run's peaks and its differences from the
        original cartilage in the same mode (empty differences when the original failed)."""
        rows = []
        for v in self.variants:
            for mode in MODES:
                res = self.results.get((v.name, mode))
                if res is None:
                    continue
                s = res.summary()
                row = {
                    "variant": v.name,
                    "mode": mode,
                    "thickness_mm": 1e3 * self.base_thickness_m * v.thickness_factor,
                    "modulus_factor": v.modulus_factor,
                    "instants_solved": s["instants_solved"],
                    "peak_hcf_bw": s["peak_hcf_bw"],
                    "peak_pressure_mpa": s["peak_pressure_mpa"],
                    "max_contact_area_mm2": s["max_contact_area_mm2"],
                    "max_head_translation_mm": s["max_head_translation_mm"],
                }
                ref = self.results.get((self.variants[0].name, mode))
                if ref is not None:
                    row |= _differences(res, ref)
                rows.append(row)
        return rows

    def coupled_vs_uncoupled(self) -> list[dict]:
        """Per variant, :func:`hipocp.results.compare` of its coupled and uncoupled runs."""
        rows = []
        for v in self.variants:
            c, u = self.results.get((v.name, "coupled")), self.results.get((v.name, "uncoupled"))
            if c is not None and u is not None:
                rows.append({"variant": v.name} | compare(c, u))
        return rows

    def findings(self) -> list[dict]:
        """The paper's findings, each with hipocp's largest value and whether it holds."""
        cvu = self.coupled_vs_uncoupled()
        rows = [r for r in self.table() if "hcf_max_diff_pct" in r]
        variants = [r for r in rows if r["variant"] != self.variants[0].name]

        def finding(text, values, limit):
            worst = float(max(values)) if values else float("nan")
            return {
                "finding": text,
                "limit_pct": limit,
                "hipocp_max_pct": worst,
                "holds": bool(values) and worst < limit,
            }

        return [
            finding(
                "coupled vs uncoupled HCF differ < 1 %",
                [r["coupled_vs_uncoupled_hcf_max_diff_pct"] for r in cvu],
                1.0,
            ),
            finding(
                "coupled vs uncoupled muscle forces differ < 5 %",
                [r["coupled_vs_uncoupled_muscle_max_diff_pct"] for r in cvu],
                5.0,
            ),
            finding(
                "cartilage variants change the HCF < 5 %",
                [r["hcf_max_diff_pct"] for r in variants],
                5.0,
            ),
            finding(
                "cartilage variants change muscle forces < 5 %",
                [r["muscle_max_diff_pct"] for r in variants],
                5.0,
            ),
        ]


def sensitivity_study(
    problem: Problem,
    *,
    variants: tuple[CartilageVariant, ...] = LI_VARIANTS,
    modes: tuple[str, ...] = MODES,
    client=None,
    store: ResultStore | None = None,
    progress: bool = True,
) -> SensitivityStudy:
    """Solve ``problem`` for every cartilage variant and mode, one Dask task each.

    Parameters
    ----------
    problem : any problem with a cartilage; its mode is replaced by each of ``modes``.
    variants : the first is the reference of the differences (``LI_VARIANTS``: the original).
    client : a :class:`distributed.Client` (``None``: run here, one after the other).
    store : optional :class:`~hipocp.studies.engine.ResultStore`; a rerun skips the runs stored.
    """
    if problem.cartilage is None:
        raise ValueError("the sensitivity study needs a problem with a cartilage model")
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate variant names: {names}")
    runs = {f"{v.name}__{m}": {"variant": v, "mode": m} for v in variants for m in modes}
    outcome = run_study(
        _solve_variant,
        runs,
        shared={"problem": problem},
        client=client,
        store=store,
        progress=progress,
        description=f"{problem.name} sensitivity",
    )
    results = {tuple(k.split("__")): v for k, v in outcome.values.items()}
    return SensitivityStudy(
        problem.name, problem.cartilage.thickness_m, tuple(variants), results, outcome.failed
    )

"""Convergent (adaptive open-loop) unbalance control: certified analysis and robust gain synthesis."""

from robustgain.aolc.analysis import GainCertificate, ScaleCertificate, analyze, certified_scale, kappa_bound
from robustgain.aolc.blocks import (
    nominal_gain,
    performance_block,
    performance_block_alpha,
    rate_block,
    steady_state_map,
    worst_ratio,
)
from robustgain.aolc.compare import CertificateViolation, Comparison, check_plants, compare_gains, monte_carlo_check
from robustgain.aolc.simulate import AdaptationHistory, simulate_adaptation
from robustgain.aolc.spec import ConvergentSpec, load_spec
from robustgain.aolc.synthesis import DKStep, SynthesisResult, default_starts, synthesize

__all__ = [
    "AdaptationHistory",
    "CertificateViolation",
    "Comparison",
    "ConvergentSpec",
    "DKStep",
    "GainCertificate",
    "ScaleCertificate",
    "SynthesisResult",
    "analyze",
    "certified_scale",
    "check_plants",
    "compare_gains",
    "default_starts",
    "kappa_bound",
    "load_spec",
    "monte_carlo_check",
    "nominal_gain",
    "performance_block",
    "performance_block_alpha",
    "rate_block",
    "simulate_adaptation",
    "steady_state_map",
    "synthesize",
    "worst_ratio",
]

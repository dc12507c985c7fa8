"""Workflows that join the simulator and the calibration: a simulated lab campaign, the demo."""

from .campaign import Campaign, campaign_profiles, run_campaign, true_coefficients
from .demo import DemoResult, run_demo

__all__ = ["Campaign", "campaign_profiles", "run_campaign", "true_coefficients", "DemoResult", "run_demo"]

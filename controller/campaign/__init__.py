"""Robustness campaigns: many closed-loop missions over sampled plants, faults and controllers.

A campaign file (:mod:`controller.campaign.spec`) names a base parameter set, a mission, the
controllers to compare, and the quantities to vary: plant parameters by name, faults and
disturbances (:mod:`controller.campaign.quantities`), each fixed, drawn from a distribution
(:mod:`controller.campaign.distributions`) or on a grid, by a sampling plan
(:mod:`controller.campaign.sampling`). Every run is a task, a pure function of the campaign and its
run id (:mod:`controller.campaign.task`), flown on any executor -- serial, local processes, a Dask
cluster (:mod:`controller.campaign.executors`) -- with the same rows; the rows go into a Parquet
dataset as runs finish (:mod:`controller.campaign.store`), and the report summarises them
(:mod:`controller.campaign.report`)::

    from controller.campaign import load_campaign, read_rows, run_campaign

    spec = load_campaign("examples/campaigns/robustness.toml")
    result = run_campaign(spec, "out/robustness", executor="processes", workers=2)
    table = read_rows("out/robustness")          # a pyarrow.Table, one row per run and controller
"""

from controller.campaign.run import CampaignResult, ReplayResult, replay_run, run_campaign
from controller.campaign.sampling import case_values, plan_table, run_seed
from controller.campaign.spec import CampaignSpec, ControllerSpec, campaign_from_dict, load_campaign
from controller.campaign.store import read_rows

__all__ = [
    "CampaignResult", "CampaignSpec", "ControllerSpec", "ReplayResult", "campaign_from_dict", "case_values",
    "load_campaign", "plan_table", "read_rows", "replay_run", "run_campaign", "run_seed",
]

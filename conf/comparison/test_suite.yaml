# The README's test-suite comparison table: `make comparison-suite`
# (scripts/suite_comparison.py, rlsmc/reporting/suite_comparison.py; docs/evaluation.md).
# Not a Hydra config group: the one list of what the table shows, one row per entry, in order.
#
# - `runs`: a glob (or a list of globs) of run dirs, relative to the repository root: the seeds
#   of one configuration. Each run's suite_<suite>.json is read; where it is missing the run's
#   policy is evaluated (scripts/evaluate.py <the run's overrides> suite=<suite>
#   controller=policy policy.run_dir=<run>) and suite_<suite>.{json,md} and its figures are
#   copied into the run dir. An entry whose glob matches no run dir is skipped with a note.
# - `controller`: a model-based law, one deterministic run in `dir`, evaluated there
#   (scripts/evaluate.py <overrides> suite=<suite> controller=<controller> hydra.run.dir=<dir>)
#   if it has no suite_<suite>.json.
# The test suite is for reporting only: nothing here selects a policy.
suite: test
rows:
  - {name: "recommended (`+exp=robust`: E42 with the reward -|e1| - 0.1 |e2|, E46; seeds 30-34, one population job)",
     runs: docs/results/robust/agent_*}
  - {name: "the same (E45) on fresh seeds 50-54, before its adoption (one population job)",
     runs: docs/results/exploration_runs/e45_s50_54/agent_*}
  - {name: "the recipe over the 10 seeds it has run (30-34, 50-54: the two sets above)",
     runs: [docs/results/robust/agent_*, docs/results/exploration_runs/e45_s50_54/agent_*]}
  - {name: "E42 (`+exp=robust_e42`: E41 keeping the average of the actor's weights, the quadratic reward; the recipe of sessions 20-23) on seeds 30-34",
     runs: docs/results/robust_e42/agent_*}
  - {name: "E42 on fresh seeds 35-39 (its confirmation: the same training as E41's runs there; two population jobs)",
     runs: [docs/results/exploration_runs/e42_s35_37/agent_*, docs/results/exploration_runs/e42_s38_39/agent_*]}
  - {name: "E42 on fresh seeds 40-44 (a third seed set: E43's control arm; one population job)",
     runs: docs/results/exploration_runs/e42_s40_44/agent_*}
  - {name: "E42 over the 15 seeds it has run (30-44: the three sets above)",
     runs: [docs/results/robust_e42/agent_*, docs/results/exploration_runs/e42_s35_37/agent_*,
            docs/results/exploration_runs/e42_s38_39/agent_*, docs/results/exploration_runs/e42_s40_44/agent_*]}
  - {name: "E44: E42 with constant set-points in the reference draws, fresh seeds 45-49 (not kept)",
     runs: docs/results/exploration_runs/e44_s45_49/agent_*}
  - {name: "E43: E42 keeping only from episode 1,600 on (`trainer.select_from=1600`), seeds 40-44: E42's kept policies on every seed (not kept)",
     runs: docs/results/exploration_runs/e43_s40_44/agent_*}
  - {name: "E41 (`+exp=robust_e41`: the same training, the trained weights kept; the recipe of sessions 18-19) on seeds 30-34",
     runs: docs/results/robust_e41/agent_*}
  - {name: "E41 on fresh seeds 35-39 (a second seed set; no selection; two population jobs)",
     runs: [docs/results/exploration_runs/e41_s35_37/agent_*, docs/results/exploration_runs/e41_s38_39/agent_*]}
  - {name: "E41 over the 10 seeds it has run (30-39: the two sets above)",
     runs: [docs/results/robust_e41/agent_*, docs/results/exploration_runs/e41_s35_37/agent_*,
            docs/results/exploration_runs/e41_s38_39/agent_*]}
  - {name: "E38 (`+exp=robust_e38`, gamma = 1; the recipe of sessions 16-17) on seeds 30-34 (E41's confirmation arm)",
     runs: docs/results/exploration_runs/e38_s30_34/agent_*}
  - {name: "E38 on seeds 15-19 (its adoption's arm)", runs: docs/results/robust_e38/agent_*}
  - {name: "E38 on fresh seeds 20-24 (a second seed set; no selection)",
     runs: docs/results/exploration_runs/e38_s20_24/agent_*}
  - {name: "E38 on fresh seeds 25-29 (a third seed set; no selection)",
     runs: docs/results/exploration_runs/e38_s25_29/agent_*}
  - {name: "E38 over all 20 seeds it has run (15-34: the four sets above)",
     runs: [docs/results/robust_e38/agent_*, docs/results/exploration_runs/e38_s20_24/agent_*,
            docs/results/exploration_runs/e38_s25_29/agent_*, docs/results/exploration_runs/e38_s30_34/agent_*]}
  - {name: "E40: E38 with gamma = 0.95, seeds 25-29 (not kept)",
     runs: docs/results/exploration_runs/e40_g095_s25_29/agent_*}
  - {name: "E39: E38 at 4,800 episodes, seeds 15-19 (not kept; on seeds 20-24 it kept E38's policies)",
     runs: docs/results/exploration_runs/e39_s15_19/agent_*}
  - {name: "E37 on seeds 15-19 (E38's confirmation arm)",
     runs: docs/results/exploration_runs/confirm_e37_s15_19/agent_*}
  - {name: "E37 (`+exp=robust_e37`: draws, Huber, d_hat, 64 wide, selected on validation_groups; seeds 0-4)",
     runs: docs/results/robust_e37/agent_*}
  - {name: "E37 on fresh seeds 10-14 (its confirmation)",
     runs: docs/results/exploration_runs/confirm_e37_s10_14/agent_*}
  - {name: "E34 on seeds 10-14, selected on validation_groups (the confirmation's other arm)",
     runs: docs/results/exploration_runs/confirm_e34g_s10_14/agent_*}
  - {name: "E36: E37 selected on the 10-case validation suite",
     runs: docs/results/exploration_runs/dhat_draws_3200/agent_*}
  - {name: "previous recipe (with d_hat, no draws: E34)", runs: docs/results/robust_e34/agent_*}
  - {name: "previous recipe (no d_hat: E31)", runs: docs/results/robust_e31/agent_*}
  - {name: "E19 (neither d_hat nor t for the critic)", runs: docs/results/robust_e19/agent_*}
  - {name: "recipe before (q = [1, 1], 800 episodes)", runs: docs/results/robust_q11/seed_*}
  - {name: "recipe before, one population job", runs: docs/results/robust_population/agent_*}
  - {name: "paper (`+exp=paper`)", runs: docs/results/paper/seed_*}
  - {name: "`+exp=paper_improved`", runs: docs/results/paper_improved/seed_*}
  - {name: "DDPG-MLP (`+exp=paper actor=mlp`)", runs: docs/results/ddpg_mlp/seed_*}
  - {name: "TD3 + SMC head (`+exp=paper loss=td3`)", runs: docs/results/td3_smc/seed_*}
  - {name: "SB3 SAC (`peer=sac`; the recipe's footing, p = 1: `make results-peers PEER_EXP=robust`)",
     runs: docs/results/peers_robust/sac/seed_*}
  - {name: "SB3 TD3 (`peer=td3`; the recipe's footing, p = 1)", runs: docs/results/peers_robust/td3/seed_*}
  - {name: "SB3 TD3 (`peer=td3`; E42's footing, the quadratic reward: `make results-peers PEER_EXP=robust_e42`)",
     runs: docs/results/peers_robust_e42/td3/seed_*}
  - {name: "SB3 SAC (`peer=sac`; E42's footing)", runs: docs/results/peers_robust_e42/sac/seed_*}
  - {name: "SB3 TD3 (`peer=td3`; E34's footing)", runs: docs/results/peers/td3/seed_*}
  - {name: "SB3 SAC (`peer=sac`; E34's footing)", runs: docs/results/peers/sac/seed_*}
  - {name: nominal SMC, controller: nominal, dir: docs/results/suite_baselines/nominal,
     overrides: [+exp=paper]}
  - {name: oracle SMC (true plant), controller: oracle, dir: docs/results/suite_baselines/oracle,
     overrides: [+exp=paper]}
  - {name: boundary-layer SMC, controller: boundary_layer,
     dir: docs/results/suite_baselines/boundary_layer, overrides: [+exp=paper]}
  - {name: super-twisting SMC, controller: super_twisting,
     dir: docs/results/suite_baselines/super_twisting, overrides: [+exp=paper]}

#include "src/cli_cluster.h"

namespace pettwin::app {

void AddMergeCommand(CLI::App& cli, MergeArgs& merge) {
  CLI::App* command = merge.command = cli.add_subcommand(
      "merge",
      "Join the shards of a study's Monte Carlo (pettwin run --shard I/N) into the summary, "
      "tables and figures of the single-process run, or finish a design search from its shards "
      "(pettwin design --shard I/N) into the rig and report (docs/cluster.md)");
  command->add_option("out", merge.options.out, "Folder of the merged result")->required();
  command->add_option("shards", merge.options.shards, "The shards' folders, every one once")
      ->required();
}

void AddSweepCommand(CLI::App& cli, SweepArgs& sweep) {
  SweepOptions& options = sweep.options;
  CLI::App* command = sweep.command = cli.add_subcommand(
      "sweep",
      "One run per point of a grid of scenario keys, each in its own folder, indexed by "
      "runs.csv; a rerun skips the points complete (docs/cluster.md)");
  command->add_option("scenario", sweep.scenario, "Scenario file (YAML)")->required();
  command
      ->add_option("--grid", options.grid,
                   "key=v1,v2,... or key=from:to:step (repeatable: the product of the grids)")
      ->required();
  command->add_option("--out", sweep.out_dir, "Sweep folder (default: results/<scenario name>/)");
  command->add_option("--set", options.run.set, "Override a scenario key: --set key=value");
  command->add_option("--shard", options.shard, "Run shard I of N (from 0) of the points");
  command->add_flag("--strict", options.run.strict,
                    "Exit 1 when a solve of a point did not converge");
}

void AddSubmitCommand(CLI::App& cli, SubmitArgs& submit) {
  SubmitOptions& options = submit.options;
  CLI::App* command = submit.command = cli.add_subcommand(
      "submit",
      "Run a study's Monte Carlo as shards and merge them: on Slurm (--slurm: an sbatch array "
      "and a merge job after it) or here (--local-jobs N) (docs/cluster.md)");
  command->add_option("scenario", submit.scenario, "Scenario file (YAML)")->required();
  command->add_option("--out", submit.out_dir,
                      "Folder for shard-I/, logs/ and merged/ (default: results/<scenario name>/)");
  command->add_option("--set", options.run.set, "Override a scenario key: --set key=value");
  auto* slurm = command->add_flag("--slurm", options.slurm, "Submit to Slurm with sbatch");
  auto* local = command->add_option("--local-jobs", options.local_jobs,
                                    "Run the shards here, this many at a time")
                    ->check(CLI::PositiveNumber);
  slurm->excludes(local);
  command->add_option("--shards", options.shards, "Number of shards (8)")
      ->check(CLI::PositiveNumber);
  command->add_option("--partition", options.partition, "Slurm partition (default: the cluster's)")
      ->needs(slurm);
  command->add_option("--time", options.time, "Slurm time limit per task (01:00:00)")
      ->needs(slurm);
  command->add_option("--cpus", options.cpus, "Slurm CPUs per task: the shard's threads (1)")
      ->check(CLI::PositiveNumber)
      ->needs(slurm);
  command->add_flag("--dry-run", options.dry_run, "Print the sbatch scripts, submit nothing")
      ->needs(slurm);
}

}  // namespace pettwin::app

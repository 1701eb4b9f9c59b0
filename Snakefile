# SSS (Soft Skeleton Solver): every figure of the paper, for every case study in config/config.yaml.
#
#   snakemake --cores 2                      # the whole run (profiles/default is picked up automatically)
#   snakemake --cores 2 --configfile my.yaml # another configuration (replaces config/config.yaml)
#   snakemake --report results/report.html   # browsable report with the figures and their captions
#
# The rules are thin: workflow/scripts/*.py adapters read snakemake.input/params and call the sss library.

from pathlib import Path

from snakemake.utils import min_version

min_version("8.0")


report: "workflow/report/workflow.rst"

# config/config.yaml unless a --configfile/--config was given (so a test config is not merged into it)
if not config:

    configfile: str(Path(workflow.basedir) / "config" / "config.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/data.smk"
include: "workflow/rules/skeleton.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/paper.smk"
include: "workflow/rules/batch.smk"
include: "workflow/rules/placement.smk"


rule all:
    input:
        all_outputs(),
        counted_outputs,  # an animals: auto case's, after its count (a checkpoint)
    default_target: True

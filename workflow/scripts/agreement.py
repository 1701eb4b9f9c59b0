"""Rules of workflow/rules/paper.smk (sss.cases.drawn, sss.cases.agreement, sss.plots.agreement, sss.plots.paper).

- rule drawn_curves: the curves drawn over the frames -> drawn.npz
- rule agreement: our skeleton against them -> agreement.csv, agreement.md
- rule paper_figure: one figure (agreement, kinematics, arms) in every configured format
"""
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    rule = snakemake.rule
    if rule == "drawn_curves":
        from sss.cases.drawn import DrawnSpec, drawn_video, save_drawn

        spec = DrawnSpec.from_config(snakemake.params.agreement, snakemake.params.roi)
        frames, curves = drawn_video(snakemake.input.video, spec)
        save_drawn(snakemake.output[0], frames, curves, spec.names)
        log.info("%d frames, curves %s", len(frames), ", ".join(spec.names))
    elif rule == "agreement":
        from sss.cases.agreement import write_agreement

        text = write_agreement(snakemake.input.skeleton, snakemake.input.drawn, snakemake.output.csv,
                               snakemake.output.md, snakemake.wildcards.case,
                               (snakemake.params.agreement or {}).get("notes"))
        log.info("\n%s", text)
    else:
        from sss.plots.figures import save
        from sss.plots.paper import PAPER_FIGURES

        fig = PAPER_FIGURES[snakemake.wildcards.fig](dict(snakemake.input), dict(snakemake.params),
                                                     snakemake.wildcards.case)
        save(fig, list(snakemake.output))
        log.info("wrote %s", ", ".join(snakemake.output))

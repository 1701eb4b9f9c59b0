# The paper's own recordings (data/inoue, the authors' GIFs): our skeleton against the skeletons the
# authors drew over the frames. A case with an `agreement:` block (config/schema.yaml) gets
#   drawn.npz      the drawn curves of every frame, by colour (sss.cases.drawn.drawn_video)
#   agreement.csv  per frame and arm: distances both ways, length ratio, end distances
#   agreement.md   summary, worst frames and a reading of each difference, from those numbers
# and its figures in PAPER_FIGURES (agreement, kinematics, arms; sss.plots.agreement / sss.plots.paper).

rule drawn_curves:
    input:
        video=lambda w: source_input(w.case)["video"],
    output:
        f"{R}/{{case}}/agreement/drawn.npz",
    params:  # the notes are only written into agreement.md: editing them does not redraw
        agreement=lambda w: _sorted({k: v for k, v in CASES[w.case]["agreement"].items() if k != "notes"}),
        roi=lambda w: CASES[w.case]["skeletonize"].get("roi"),
    wildcard_constraints:
        case=_alt(AGREEMENT),
    log:
        f"{R}/logs/drawn_curves/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/drawn_curves/{{case}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/agreement.py"


rule agreement:
    input:
        skeleton=lambda w: skeleton_of(w.case),
        drawn=f"{R}/{{case}}/agreement/drawn.npz",
    output:
        csv=f"{R}/{{case}}/agreement.csv",
        md=f"{R}/{{case}}/agreement.md",
    params:
        agreement=case_param("agreement"),
    wildcard_constraints:
        case=_alt(AGREEMENT),
    log:
        f"{R}/logs/agreement/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/agreement/{{case}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/agreement.py"


rule paper_figure:
    input:
        unpack(paper_figure_inputs),
    output:
        **{
            f: (
                report(
                    f"{R}/figures/{{fig}}_{{case}}.{f}",
                    caption="../report/figure.rst",
                    category="Figures",
                    subcategory="{case}",
                )
                if f == "png"
                else f"{R}/figures/{{fig}}_{{case}}.{f}"
            )
            for f in FORMATS
        },
    params:
        snapshots=case_param("snapshots"),
        agreement=case_param("agreement"),
    wildcard_constraints:
        fig="|".join(PAPER_FIGURES),
    log:
        f"{R}/logs/figure/{{fig}}_{{case}}.log",
    benchmark:
        f"{R}/benchmarks/figure/{{fig}}_{{case}}.tsv"
    resources:
        mem_mb=1500,
    script:
        "../scripts/agreement.py"

# Sensor placement (issue 13, beyond the paper): where along the arm k sensors capture the most memory,
# for every case with a memory block. sss.analysis.placement; method and results: docs/placement.md.

rule placement:
    input:
        features=f"{R}/{{case}}/analysis/features.npz",
        meta=lambda w: generator_meta(w.case),
    output:
        f"{R}/{{case}}/analysis/placement.csv",
    params:
        memory=case_param("memory"),
        placement=PLACEMENT,
    threads: lambda w: CASES[w.case]["memory"]["n_jobs"]
    wildcard_constraints:
        case=_alt(MEMORY),
    log:
        f"{R}/logs/placement/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/placement/{{case}}.tsv"
    resources:
        mem_mb=1500,
        runtime=10,
    script:
        "../scripts/placement.py"


rule placement_figure:
    input:
        table=f"{R}/{{case}}/analysis/placement.csv",
        skeleton=lambda w: skeleton_of(w.case),
        source=lambda w: list(source_input(w.case).values())[0],
        meta=lambda w: generator_meta(w.case),
    output:
        **{
            f: (
                report(
                    f"{R}/figures/placement_{{case}}.{f}",
                    caption="../report/placement.rst",
                    category="Figures",
                    subcategory="{case}",
                )
                if f == "png"
                else f"{R}/figures/placement_{{case}}.{f}"
            )
            for f in FORMATS
        },
    wildcard_constraints:
        case=_alt(MEMORY),
    log:
        f"{R}/logs/placement_figure/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/placement_figure/{{case}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/placement.py"

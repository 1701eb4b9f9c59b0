# Figures: one rule for every figure of every case (results/figures/<figure>_<case>.<format>).
# Which figures a case gets: config `figures:`; what each shows: workflow/report/figure.rst.

rule figure:
    input:
        unpack(figure_inputs),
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
        memory=case_param("memory"),
    wildcard_constraints:
        fig="|".join(FIGURES),
    log:
        f"{R}/logs/figure/{{fig}}_{{case}}.log",
    benchmark:
        f"{R}/benchmarks/figure/{{fig}}_{{case}}.tsv"
    resources:
        mem_mb=1500,
    script:
        "../scripts/figure.py"

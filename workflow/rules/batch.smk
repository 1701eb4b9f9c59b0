# Many videos: results/summary.csv (one row per case and camera view: frames, fraction ok, flag reasons
# counted, median length, ms/frame) with its figure, and each case's exports (config `export:`) into
# results/<case>/export/<case>.<suffix> (sss.io.export; docs/formats.md, Exports).

rule summary:
    input:
        unpack(summary_rows),
    output:
        csv=f"{R}/summary.csv",
        figures=multiext(f"{R}/figures/summary", *[f".{f}" for f in FORMATS]),
    params:
        videos=summary_videos,
    log:
        f"{R}/logs/summary.log",
    benchmark:
        f"{R}/benchmarks/summary.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/summary.py"


for _fmt, _suffixes in SUFFIXES.items():

    rule:
        name:
            f"export_{_fmt}"
        input:
            skeleton=lambda w: skeleton_of(w.case),
        output:
            [f"{R}/{{case}}/export/{{case}}{s}" for s in _suffixes],
        params:
            fmt=_fmt,
            points=case_param("export_points"),
        log:
            f"{R}/logs/export/{{case}}_{_fmt}.log",
        benchmark:
            f"{R}/benchmarks/export/{{case}}_{_fmt}.tsv"
        resources:
            mem_mb=1000,
        script:
            "../scripts/export.py"

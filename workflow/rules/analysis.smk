# Analysis: movement of multi-arm bodies (Fig. 2B), features and the memory/NMSE sweep (Fig. 4),
# 3D from two views (appendix), Table 1 (this pipeline against scikit-image + skan), claims.md.


rule movement:
    input:
        skeleton=skeleton_of("{case}"),
    output:
        arms=f"{R}/{{case}}/movement/arm_speed_correlation.csv",
        points=f"{R}/{{case}}/movement/point_speed_correlation.npy",
        leading=f"{R}/{{case}}/movement/leading_arm.csv",
    log:
        f"{R}/logs/movement/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/movement/{{case}}.tsv"
    script:
        "../scripts/movement.py"


rule features:
    input:
        skeleton=lambda w: full_skeleton_of(w.case),
        meta=lambda w: source_input(w.case).get("meta", []),
    output:
        f"{R}/{{case}}/analysis/features.npz",
    params:
        memory=case_param("memory"),
        source=case_param("source"),
        search=[str(p) for p in SEARCH],
    wildcard_constraints:
        case=_alt(MEMORY),
    priority: 10
    log:
        f"{R}/logs/features/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/features/{{case}}.tsv"
    resources:
        mem_mb=1500,
    script:
        "../scripts/features.py"


rule sweep:
    input:
        f"{R}/{{case}}/analysis/features.npz",
    output:
        memory=f"{R}/{{case}}/analysis/memory.csv",
        capacity=f"{R}/{{case}}/analysis/capacity.csv",
        nmse=f"{R}/{{case}}/analysis/nmse.csv",
        reconstruction=f"{R}/{{case}}/analysis/reconstruction.csv",
    params:
        memory=case_param("memory"),
    threads: lambda w: CASES[w.case]["memory"]["n_jobs"]
    priority: 10
    log:
        f"{R}/logs/sweep/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/sweep/{{case}}.tsv"
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/sweep.py"


rule stereo3d:
    input:
        front=skeleton_of("{case}", "_front"),
        side=skeleton_of("{case}", "_side"),
        truth=f"{R}/{{case}}/data/truth3d.npz",
    output:
        npz=f"{R}/{{case}}/stereo/skeleton3d.npz",
        csv=f"{R}/{{case}}/stereo/stereo.csv",
        error=f"{R}/{{case}}/stereo/error.csv",
    wildcard_constraints:
        case=_alt(STEREO),
    log:
        f"{R}/logs/stereo3d/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/stereo3d/{{case}}.tsv"
    script:
        "../scripts/stereo3d.py"


rule table1_case:
    input:
        unpack(lambda w: source_input(w.case)),
        skeleton=lambda w: skeleton_of(w.case),
        frames=f"{R}/{{case}}/skeleton/frames.csv",
        truth=f"{R}/{{case}}/data/truth.npz",
    output:
        f"{R}/{{case}}/table1.csv",
    params:
        # a new sss.baseline (when it lands) reruns the comparison
        baseline=lambda w: baseline_version(),
        overrides=case_param("skeletonize"),
        n_frames=50,
    log:
        f"{R}/logs/table1/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/table1/{{case}}.tsv"
    script:
        "../scripts/table1.py"


rule table1:
    input:
        expand(f"{R}/{{case}}/table1.csv", case=config["table1_cases"]),
    output:
        csv=report(f"{R}/figures/table1.csv", caption="../report/table1.rst", category="Table 1"),
        md=f"{R}/figures/table1.md",
    log:
        f"{R}/logs/table1/all.log",
    benchmark:
        f"{R}/benchmarks/table1/all.tsv"
    script:
        "../scripts/table1_merge.py"


rule claims:
    input:
        unpack(claims_inputs),
    output:
        report(f"{R}/claims.md", caption="../report/claims.rst", category="Claims"),
    log:
        f"{R}/logs/claims.log",
    benchmark:
        f"{R}/benchmarks/claims.tsv"
    script:
        "../scripts/claims.py"

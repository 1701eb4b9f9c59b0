# Frames in: a synthetic case study is generated (video + ground truth + meta.json); a user's video is
# read where it is (config: source.video), so there is no rule for it.


rule synth:
    output:
        meta=f"{R}/{{case}}/data/meta.json",
        truth=f"{R}/{{case}}/data/truth.npz",
    params:
        source=case_param("source"),
    wildcard_constraints:
        case=_alt([c for c in SYNTH if c not in STEREO]),
    log:
        f"{R}/logs/synth/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/synth/{{case}}.tsv"
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/synth.py"


use rule synth as synth_stereo with:
    output:
        meta=f"{R}/{{case}}/data/meta.json",
        truth=f"{R}/{{case}}/data/truth3d.npz",
        views=[f"{R}/{{case}}/data/{v}/meta.json" for v in ("front", "side")],
    wildcard_constraints:
        case=_alt(STEREO),

# Skeletons: every frame of every view -> skeleton.npz (+ frames.csv quality table, preview.png).
# A bulky case (temp_skeleton: true, e.g. the soft arm at N_dim = 10,010) writes skeleton_full.npz as a
# temp() file; its kept skeleton.npz is downsampled to browse_points per curve.


rule skeletonize:
    input:
        unpack(skeleton_input),
    output:
        npz=f"{R}/{{case}}/skeleton{{view}}/skeleton.npz",
        csv=f"{R}/{{case}}/skeleton{{view}}/frames.csv",
        preview=f"{R}/{{case}}/skeleton{{view}}/preview.png",
    params:
        overrides=case_param("skeletonize"),
        search=[str(p) for p in SEARCH],
        corrections=inline_corrections,
    wildcard_constraints:
        case=_alt([c for c in CASES if c not in TEMP and c not in PARENT and c not in AUTO]),
    threads: lambda w: CASES[w.case]["threads"]
    log:
        f"{R}/logs/skeletonize/{{case}}{{view}}.log",
    benchmark:
        f"{R}/benchmarks/skeletonize/{{case}}{{view}}.tsv"
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/skeletonize.py"


# A case with animals: auto, as rule skeletonize but a checkpoint: the jobs of its animals are planned
# from the count its skeleton.npz records, once it has run (counted_outputs, common.smk). (`use rule`
# makes a rule, never a checkpoint, so the directives are repeated.)
if AUTO:

    checkpoint skeletonize_animals:
        input:
            unpack(skeleton_input),
        output:
            npz=f"{R}/{{case}}/skeleton{{view}}/skeleton.npz",
            csv=f"{R}/{{case}}/skeleton{{view}}/frames.csv",
            preview=f"{R}/{{case}}/skeleton{{view}}/preview.png",
        params:
            overrides=case_param("skeletonize"),
            search=[str(p) for p in SEARCH],
            corrections=inline_corrections,
        wildcard_constraints:
            case=_alt(AUTO),
        threads: lambda w: CASES[w.case]["threads"]
        log:
            f"{R}/logs/skeletonize/{{case}}{{view}}.log",
        benchmark:
            f"{R}/benchmarks/skeletonize/{{case}}{{view}}.tsv"
        resources:
            mem_mb=1000,
            runtime=30,
        script:
            "../scripts/skeletonize.py"


use rule skeletonize as skeletonize_full with:
    priority: 10  # the long pole of a full run (the soft arm): start it as soon as its video exists
    input:
        unpack(lambda w: {**source_input(w.case), **corrections_input(w.case)}),
    output:
        npz=temp(f"{R}/{{case}}/skeleton/skeleton_full.npz"),
        csv=f"{R}/{{case}}/skeleton/frames.csv",
        preview=f"{R}/{{case}}/skeleton/preview.png",
    wildcard_constraints:
        case=_alt(TEMP),
    log:
        f"{R}/logs/skeletonize/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/skeletonize/{{case}}.tsv"


# One animal of a several-animal case as a single body's skeleton.npz and frames.csv (docs/formats.md).
rule animal_skeleton:
    input:
        npz=lambda w: skeleton_of(parent_of(w.case)[0]),
        csv=lambda w: f"{R}/{parent_of(w.case)[0]}/skeleton/frames.csv",
    output:
        npz=f"{R}/{{case}}/skeleton/skeleton.npz",
        csv=f"{R}/{{case}}/skeleton/frames.csv",
    params:
        animal=lambda w: parent_of(w.case)[1],
    wildcard_constraints:
        case=_alt(list(PARENT) + AUTO_ANIMALS),
    log:
        f"{R}/logs/animal_skeleton/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/animal_skeleton/{{case}}.tsv"
    script:
        "../scripts/animal_skeleton.py"


rule browse_skeleton:
    input:
        f"{R}/{{case}}/skeleton/skeleton_full.npz",
    output:
        f"{R}/{{case}}/skeleton/skeleton.npz",
    params:
        n_points=case_param("browse_points"),
    wildcard_constraints:
        case=_alt(TEMP),
    log:
        f"{R}/logs/browse_skeleton/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/browse_skeleton/{{case}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/browse_skeleton.py"


rule overlay:
    input:
        unpack(
            lambda w: {
                **{f"source{v}": list(source_input(w.case, v).values())[0] for v in views(w.case)},
                **{f"skeleton{v}": skeleton_of(w.case, v) for v in views(w.case)},
            }
        ),
    output:
        f"{R}/{{case}}/overlay.mp4",
    params:
        overlay=case_param("overlay"),
    log:
        f"{R}/logs/overlay/{{case}}.log",
    benchmark:
        f"{R}/benchmarks/overlay/{{case}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/overlay.py"


# The review sheets (sss review): one PNG per stretch to look at (at most 20, the longest), with the
# corrections line that fixes it; index.md and corrections.yaml list them; and the review page index.html
# (sss.review_page: scrub the run, make the corrections in the browser). The caption links the page.
rule review:
    input:
        unpack(lambda w: {"skeleton": skeleton_of(w.case, w.view),
                          "frames": f"{R}/{w.case}/skeleton{w.view}/frames.csv",
                          **source_input(w.case, w.view)}),
    output:
        report(
            directory(f"{R}/{{case}}/review{{view}}"),
            patterns=["{name}.png"],
            caption="../report/review.rst",
            category="Review",
            subcategory="{case}",
        ),
    params:
        limit=20,
    log:
        f"{R}/logs/review/{{case}}{{view}}.log",
    benchmark:
        f"{R}/benchmarks/review/{{case}}{{view}}.tsv"
    resources:
        mem_mb=1000,
    script:
        "../scripts/review.py"

# Config validation and the helpers the rules share (paths, input functions, the list of targets).

from pathlib import Path

from snakemake.utils import validate

from sss.io.export import SUFFIXES
from sss.io.skeleton_file import counted_animals, has_animal_axis
from sss.cases.config import case_animals, check_config, schema_errors, yaml_duplicate_keys
from sss.cases.samples import merge_sheet_cases


def _stop(problems):
    if problems:
        raise WorkflowError("invalid config:\n" + "\n".join(f"  {p}" for p in problems))


# One line per problem naming the key and the value; then Snakemake's validate fills in the defaults.
# A key twice in a config file (e.g. two cases with one name) is an error: YAML would keep the last.
_stop([p for f in workflow.configfiles for p in yaml_duplicate_keys(f)])
_stop(schema_errors(config, Path(workflow.basedir) / "config/schema.yaml"))
validate(config, "../../config/schema.yaml", set_default=True)

# A relative path in the config is looked up in the working directory, then next to the Snakefile.
SEARCH = [Path.cwd(), Path(workflow.basedir)]
# The rows of a sample sheet (samples:) and the files of a videos: glob become ordinary cases.
_stop(merge_sheet_cases(config, SEARCH, Path(workflow.basedir) / "workflow/schemas"))
validate(config, "../../config/schema.yaml", set_default=True)
# A missing video whose source names its origin (the paper's GIFs) says in one line where to get it.
_stop([f"cases.{c}.source.video = {e['source']['video']!r} is missing: get it from {e['source']['origin']}"
       for c, e in config["cases"].items() if "video" in e["source"] and e["source"].get("origin")
       and not any((p / e["source"]["video"]).exists() for p in SEARCH)])
_stop(check_config(config, SEARCH))

R = config["results"]
CASES = config["cases"]
FORMATS = config["figure_formats"]
SYNTH = [c for c, e in CASES.items() if "synth" in e["source"]]
STEREO = [c for c, e in CASES.items() if e["source"].get("synth") == "stereo_arm"]
TEMP = [c for c, e in CASES.items() if e["temp_skeleton"]]
MEMORY = [c for c, e in CASES.items() if "memory" in e]
# A case with several animals (skeletonize.animals: N) is skeletonized once, all animals together; each
# animal is then a case of its own, "<case>/animal<k>" (results/<case>/animal<k>/), whose skeleton is cut
# from the whole (rule animal_skeleton) and which gets the case's figures and review sheets.
PARENT = {}  # "<case>/animal<k>" -> (case, k)
# A case with animals: auto is skeletonized as a checkpoint (skeletonize_animals, skeleton.smk): its
# animals, "<case>/animal<k>" as above, are planned once the count its skeleton records is known
# (counted_outputs); a count of one (the run fell back to one body) makes it a one-body case.
AUTO = [c for c, e in CASES.items() if case_animals(e) == "auto"]
for _c, _e in list(CASES.items()):
    _n = case_animals(_e)
    for _k in range(1, _n + 1) if _c not in AUTO and _n > 1 else ():
        CASES[f"{_c}/animal{_k}"] = {**_e, "export": []}
        PARENT[f"{_c}/animal{_k}"] = (_c, _k)
SEVERAL = sorted({c for c, _ in PARENT.values()})
AUTO_ANIMALS = [f"{c}/animal[1-9][0-9]*" for c in AUTO]  # the wildcard patterns of their animals' cases
for _c in config["table1_cases"]:
    if _c not in CASES or _c not in SYNTH or _c in STEREO:
        raise WorkflowError(f"table1_cases: {_c!r} is not a single-view synthetic case of cases:")


def _alt(names):
    """Regex alternation of names (matches nothing when the list is empty)."""
    return "|".join(names) if names else "(?!x)x"


wildcard_constraints:
    case=_alt(list(CASES) + AUTO_ANIMALS),
    view="(|_front|_side)",


def parent_of(case):
    """(case, k) of the animal case "<case>/animal<k>" (of a fixed number or of a counted case), else None."""
    if case in PARENT:
        return PARENT[case]
    head, sep, k = case.rpartition("/animal")
    return (head, int(k)) if sep and head in AUTO and k.isdigit() else None


def case_entry(case):
    """The config entry of a case; an animal's is its case's, without the exports (the case has them)."""
    return CASES[case] if case in CASES else {**CASES[parent_of(case)[0]], "export": []}


def counted_cases(case):
    """The animals' cases "<case>/animal<k>" of an animals: auto case, from the count its skeleton's
    params record; none for one body (the single body's format). In an input function: Snakemake runs
    the checkpoint first, then asks again."""
    npz = checkpoints.skeletonize_animals.get(case=case, view="").output.npz
    n = counted_animals(npz)
    return [f"{case}/animal{k}" for k in range(1, n + 1)] if n > 1 or has_animal_axis(npz) else []


def every_case():
    """CASES and the counted animals of each animals: auto case (after the counts: input functions only)."""
    return list(CASES) + [a for c in AUTO for a in counted_cases(c)]


def views(case):
    """Skeleton suffixes of a case: '' for one camera, '_front' and '_side' for the two-camera arm."""
    return ["_front", "_side"] if case in STEREO else [""]


def data_dir(case, view=""):
    """Directory a synthetic case is generated into (a view's subfolder for the two-camera arm; an
    animal's case reads its video's)."""
    return str(Path(R, (parent_of(case) or (case,))[0], "data", view[1:]))


def source_input(case, view=""):
    """Input files that give a case's frames: the video itself, or the generator's meta.json."""
    src = case_entry(case)["source"]
    if "video" in src:
        return {"video": str(next(p / src["video"] for p in SEARCH if (p / src["video"]).exists()))}
    return {"meta": f"{data_dir(case, view)}/meta.json"}


def corrections_input(case, view=""):
    """{"corrections": the case's corrections file} when config ``corrections:`` names a file (an
    input, so the skeleton reruns when it changes); inline entries reach the rule as a param."""
    given = CASES[case].get("corrections")
    if not isinstance(given, str) or view:
        return {}
    return {"corrections": str(next((p / given for p in SEARCH if (p / given).exists()), given))}


def skeleton_input(w):
    """Inputs of a skeletonize job: the case's frames and its corrections file, if any."""
    return {**source_input(w.case, w.view), **corrections_input(w.case, w.view)}


def inline_corrections(w):
    """A case's inline corrections entries (a param); None for a file (an input) or a camera view."""
    given = CASES[w.case].get("corrections")
    return None if isinstance(given, str) or getattr(w, "view", "") else _sorted(given)


def review_of(case, view=""):
    return f"{R}/{case}/review{view}"


def skeleton_of(case, view=""):
    return f"{R}/{case}/skeleton{view}/skeleton.npz"


def full_skeleton_of(case):
    """The skeleton at full N_dim (a temp() file for bulky cases)."""
    return f"{R}/{case}/skeleton/skeleton_full.npz" if case in TEMP else skeleton_of(case)


def figure(name, case):
    """One figure's files, in every configured format."""
    return multiext(f"{R}/figures/{name}_{case}", *[f".{f}" for f in FORMATS])


def case_figures(case):
    out = []
    for name in case_entry(case)["figures"]:
        out += list(figure("fig4a", case)) + list(figure("fig4b", case)) if name == "fig4" else \
            list(figure(name, case))
    return out


def case_outputs(case, one_body=True):
    """Targets of a case; ``one_body``: its figures and review sheets too (a case of several animals
    has them per animal)."""
    out = [f"{R}/{case}/skeleton{v}/frames.csv" for v in views(case)]
    if parent_of(case) is None:  # one overlay of all animals
        out.append(f"{R}/{case}/overlay.mp4")
    if one_body:
        out += case_figures(case) + [review_of(case, v) for v in views(case)]  # (skeleton.smk)
    if case in STEREO:
        out.append(f"{R}/{case}/stereo/error.csv")
    if case_entry(case).get("agreement"):  # workflow/rules/paper.smk
        out.append(f"{R}/{case}/agreement.csv")
    out += case_exports(case)  # workflow/rules/batch.smk
    if case in MEMORY:  # sensor placement (workflow/rules/placement.smk)
        out += [f"{R}/{case}/analysis/placement.csv"] + list(figure("placement", case))
    return out


def all_outputs():
    """Every target known before anything runs (an animals: auto case's per-animal ones: counted_outputs)."""
    out = [f"{R}/claims.md"] + summary_outputs()  # workflow/rules/batch.smk
    if config["table1_cases"]:
        out += list(multiext(f"{R}/figures/table1", ".csv", ".md"))
    for case in CASES:
        out += case_outputs(case, one_body=case not in SEVERAL and case not in AUTO)
    return out


def counted_outputs(wildcards):
    """Targets of each animals: auto case that its count decides: its animals' (as a fixed number's), or
    its own figures and review sheets when it is one body."""
    out = []
    for case in AUTO:
        animals = counted_cases(case)
        out += [f for a in animals for f in case_outputs(a)] if animals else \
            case_figures(case) + [review_of(case, v) for v in views(case)]
    return out


def _sorted(value):
    """Dicts with sorted keys (recursively): the params-change trigger compares values by their text,
    so the order of keys in the YAML file must not matter."""
    if isinstance(value, dict):
        return {k: _sorted(value[k]) for k in sorted(value)}
    return [_sorted(v) for v in value] if isinstance(value, list) else value


def case_param(key):
    """A params: function returning one key of the case's config entry (params-change reruns the case)."""
    return lambda w: _sorted(case_entry(w.case).get(key))


def baseline_version():
    """Version tag of sss.baseline (scikit-image + skan), or 'missing' while it is not installed."""
    import importlib.util

    spec = importlib.util.find_spec("sss.baseline")
    if spec is None:
        return "missing"
    import hashlib

    return hashlib.sha1(Path(spec.origin).read_bytes()).hexdigest()[:12]


def claims_inputs(wildcards):
    """The tables claims.md is written from (whatever the configured cases produce)."""
    out = {}
    for case in MEMORY:
        out[f"capacity_{case}"] = f"{R}/{case}/analysis/capacity.csv"
        out[f"nmse_{case}"] = f"{R}/{case}/analysis/nmse.csv"
        out[f"placement_{case}"] = f"{R}/{case}/analysis/placement.csv"
    for case in list(CASES) + [a for c in AUTO if "fig2b" in CASES[c]["figures"] for a in counted_cases(c)]:
        if "fig2b" in case_entry(case)["figures"]:
            out[f"arms_{case}"] = f"{R}/{case}/movement/arm_speed_correlation.csv"
            out[f"leading_{case}"] = f"{R}/{case}/movement/leading_arm.csv"
    if config["table1_cases"]:
        out["table1"] = f"{R}/figures/table1.csv"
    for case in STEREO:
        out[f"stereo_{case}"] = f"{R}/{case}/stereo/error.csv"
    for case, entry in CASES.items():
        if entry.get("agreement"):
            out[f"agreement_{case}"] = f"{R}/{case}/agreement.csv"
    return out


FIGURES = ["fig1", "fig2a", "fig2b", "body", "fig3", "fig4a", "fig4b", "3d", "generic"]
PAPER_FIGURES = ["agreement", "kinematics", "arms"]  # rule paper_figure (workflow/rules/paper.smk)


def figure_inputs(w):
    """Inputs of figure w.fig of case w.case (each figure function in sss.plots.figures takes these)."""
    case, fig = w.case, w.fig
    sk = {"skeleton": skeleton_of(case)} if case not in STEREO else {}
    base = {**sk, "source": list(source_input(case, views(case)[0]).values())[0]}
    if fig == "generic":  # the first view of a two-camera case
        v = views(case)[0]
        return {"skeleton": skeleton_of(case, v), "frames": f"{R}/{case}/skeleton{v}/frames.csv"}
    if fig == "fig2b":
        extra = {"truth": f"{data_dir(case)}/meta.json"} if case in SYNTH else {}
        return {
            **base,
            "arms": f"{R}/{case}/movement/arm_speed_correlation.csv",
            "points": f"{R}/{case}/movement/point_speed_correlation.npy",
            "leading": f"{R}/{case}/movement/leading_arm.csv",
            **extra,
        }
    if fig == "body":
        return {**base, "frames": f"{R}/{case}/skeleton/frames.csv"}
    if fig == "fig3":
        return {**base, "features": f"{R}/{case}/analysis/features.npz"}
    if fig in ("fig4a", "fig4b"):
        a = f"{R}/{case}/analysis"
        return {k: f"{a}/{k}.csv" for k in ("memory", "capacity", "nmse", "reconstruction")}
    if fig == "3d":
        return {
            "stereo": f"{R}/{case}/stereo/skeleton3d.npz",
            "error": f"{R}/{case}/stereo/error.csv",
            "truth": f"{R}/{case}/data/truth3d.npz",
        }
    return base  # fig1, fig2a


# -- many videos (batch.smk) ----------------------------------------------------------------------

def summary_outputs():
    return [f"{R}/summary.csv"] + list(multiext(f"{R}/figures/summary", *[f".{f}" for f in FORMATS]))


def case_exports(case):
    """Files of the exports a case asks for (config `export:`, e.g. [dlc, nwb])."""
    return [f"{R}/{case}/export/{case}{s}" for fmt in case_entry(case)["export"] for s in SUFFIXES[fmt]]


def summary_rows(wildcards):
    """{row name: frames.csv} of the summary: every case and view, each counted animal (input function)."""
    return {f"{c}{v}": f"{R}/{c}/skeleton{v}/frames.csv" for c in every_case() for v in views(c)}


def summary_videos(wildcards):
    """{row name: the video it was read from} for every row (a generator's name for synth)."""
    source = lambda c: case_entry(c)["source"]
    return {f"{c}{v}": source(c).get("video") or f"synth:{source(c)['synth']}" for c in every_case() for v in views(c)}


# -- sensor placement (placement.smk) ------------------------------------------------------------

#: candidate arc positions, sizes k = 1..k_max, what a sensor reads (tangent: the two components of
#: the tangent vector; curvature), surrogate (gaussian_mi or linear). Random placements per k: the
#: memory block's trials.
PLACEMENT = dict(n_candidates=100, k_max=20, kind="tangent", score="gaussian_mi")


def generator_meta(case):
    """A synthetic case's meta.json (its sensor_positions.json, if the generator writes one, lies next to
    it), else nothing."""
    return source_input(case).get("meta", [])


# -- the paper's own recordings (paper.smk) ------------------------------------------------------

AGREEMENT = [c for c, e in CASES.items() if e.get("agreement")]


def paper_figure_inputs(w):
    """Inputs of a figure in PAPER_FIGURES (each function in sss.plots.paper takes these)."""
    base = {"skeleton": skeleton_of(w.case), "source": source_input(w.case)["video"],
            "frames": f"{R}/{w.case}/skeleton/frames.csv"}
    if w.case in AGREEMENT:
        base.update(drawn=f"{R}/{w.case}/agreement/drawn.npz", agreement=f"{R}/{w.case}/agreement.csv")
    return base

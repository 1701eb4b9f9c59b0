$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the SSS workflow (config/config.yaml). Defaults live here, so a case entry needs
  only what differs. Applied with snakemake.utils.validate; workflow/rules/common.smk adds the checks
  a schema cannot express (files exist, start points inside the frame, parameters the library accepts).
type: object
additionalProperties: false
properties:
  results:
    type: string
    default: results
    description: directory everything is written to (relative to the working directory)
  figure_formats:
    type: array
    items: {type: string, enum: [pdf, png, svg]}
    default: [pdf, png]
    description: file formats of every figure
  table1_cases:
    type: array
    items: {type: string}
    default: []
    description: cases whose Table 1 rows (this pipeline against scikit-image + skan) are measured
  cases:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/case"}
required: [cases]

$defs:
  point:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2

  source:
    type: object
    additionalProperties: false
    description: where the frames come from - a synthetic generator (synth) or a video file (video)
    properties:
      synth:
        type: string
        enum: [dead_trout, brittle_star, hydra, soft_arm, stereo_arm]
        description: synthetic case study generator (sss.synth)
      seed: {type: integer, default: 0, description: generator seed}
      n_frames:
        type: [integer, "null"]
        minimum: 2
        default: null
        description: frames to generate (null - the paper's length)
      quick: {type: boolean, default: false, description: the generator's small, fast version}
      video: {type: string, description: path to a video, image folder or TIFF (relative paths - working directory, then next to the Snakefile)}
      input: {type: string, description: optional CSV frame,u of a binary input (memory task on your own data)}
      sensors: {type: string, description: optional CSV frame,s0,s1,... of sensor signals (baseline and NMSE)}
    oneOf:
      - required: [synth]
      - required: [video]

  skeletonize:
    type: object
    additionalProperties: false
    description: >
      overrides of sss.skeletonize.SkeletonParams (a synthetic case starts from its generator's
      suggested parameters in meta.json; a video starts from the library defaults)
    properties:
      arms: {type: integer, minimum: 1}
      basal: {anyOf: [{$ref: "#/$defs/point"}, {type: "null"}]}
      tips: {anyOf: [{type: array, items: {$ref: "#/$defs/point"}, minItems: 1}, {type: "null"}]}
      basal_mode: {type: string, enum: [auto, end, max-distance, fixed-row, fixed-column, track]}
      basal_track: {type: [string, "null"]}
      threshold: {anyOf: [{type: number, minimum: 0, maximum: 255}, {type: string, enum: [otsu, triangle]}]}
      polarity: {type: string, enum: [auto, dark, bright]}
      background: {type: string, enum: [none, median, mog2]}
      alpha: {type: number, exclusiveMinimum: 0}
      delta: {type: number, exclusiveMinimum: 0}
      smooth: {type: integer, minimum: 0}
      n_points: {type: integer, minimum: 2}
      epsilon: {type: number, exclusiveMinimum: 0}
      frames: {anyOf: [{type: array, items: {type: [integer, "null"]}, minItems: 2, maxItems: 2}, {type: "null"}]}
      roi: {anyOf: [{type: array, items: {type: integer}, minItems: 4, maxItems: 4}, {type: "null"}]}
      channel: {type: string, enum: [gray, blue, green, red]}
      min_area: {type: integer, minimum: 1}
      max_length_change: {type: number, exclusiveMinimum: 0}
      max_tip_jump: {type: [number, "null"], exclusiveMinimum: 0}
      max_hole_fraction: {type: number, exclusiveMinimum: 0}
      stop_distance: {type: number, exclusiveMinimum: 0}
      fmm_order: {type: integer, enum: [1, 2]}
      refine_ends: {type: boolean}

  memory:
    type: object
    additionalProperties: false
    description: short-term memory task and sensor reconstruction (Fig. 4; sss.analysis.sweep)
    properties:
      tau_state: {type: integer, minimum: 1, default: 11, description: "frames per input step"}
      sample_offset:
        type: [integer, "null"]
        minimum: 0
        default: null
        description: frame within each step whose state is kept (null - the last, tau_state - 1)
      k: {type: integer, minimum: 1, default: 10, description: "tangent offset, x_i = r_(i+k) - r_i"}
      sizes:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 1
        default: [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]
        description: N_select values
      trials: {type: integer, minimum: 1, default: 10}
      delays: {type: integer, minimum: 0, default: 30, description: "delays n = 0..delays"}
      washout: {type: integer, minimum: 0, default: 100}
      n_train: {type: integer, minimum: 2, default: 1250}
      n_eval: {type: integer, minimum: 2, default: 1250}
      seed: {type: integer, default: 0}
      n_jobs: {type: integer, minimum: 1, default: 2}
      example_n_select: {type: integer, minimum: 1, default: 100, description: "subset whose sensor reconstructions Fig. 4B shows"}

  case:
    type: object
    additionalProperties: false
    required: [source]
    properties:
      source: {$ref: "#/$defs/source"}
      skeletonize: {$ref: "#/$defs/skeletonize", default: {}}
      threads:
        type: integer
        minimum: 1
        default: 1
        description: >
          processes skeletonizing this case (a long video is cut into consecutive chunks tracked in
          parallel, arm identity matched at the joins; sss.skeletonize.skeletonize_video workers)
      temp_skeleton:
        type: boolean
        default: false
        description: >
          keep the full skeleton.npz only until every consumer has run (bulky N_dim, e.g. the soft arm
          at 10,010 points); downstream figures use skeleton_browse.npz
      browse_points: {type: integer, minimum: 2, default: 1000, description: "points per curve of skeleton_browse.npz"}
      memory: {$ref: "#/$defs/memory"}
      figures:
        type: array
        items: {type: string, enum: [fig1, fig2a, fig2b, body, fig3, fig4, 3d, generic]}
        default: [generic]
        description: >
          figures made for this case (fig1..fig4 - the paper's; body - snapshots and dynamics of one
          body; 3d - two-camera cases; generic - coordinates, curvature kymograph, quality)
      overlay:
        type: object
        additionalProperties: false
        default: {}
        properties:
          max_frames: {type: [integer, "null"], minimum: 1, default: null, description: "first frames drawn (null - all)"}
          scale: {type: integer, minimum: 1, default: 1, description: "upscaling of the overlay video"}
      snapshots:
        type: integer
        minimum: 1
        default: 6
        description: number of snapshot frames shown in the case's figures

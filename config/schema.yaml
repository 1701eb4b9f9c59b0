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
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/case"}
  samples:
    type: [string, "null"]
    default: null
    description: >
      sample sheet (TSV, e.g. config/samples.tsv): one case per row, columns name, video and optional
      skeletonize keys (basal_x/basal_y for basal), export, figures; rows use the defaults: block
      (workflow/schemas/samples.schema.yaml)
  videos:
    type: [string, "null"]
    default: null
    description: "glob (e.g. data/raw/*.avi) - one case per matched file, named after the file, with the defaults: block"
  defaults:
    type: object
    additionalProperties: false
    default: {}
    description: shared entries of the sample-sheet and videos-glob cases (not of cases:)
    properties:
      skeletonize: {$ref: "#/$defs/skeletonize"}
      figures: {$ref: "#/$defs/case/properties/figures"}
      export: {$ref: "#/$defs/case/properties/export"}
      export_points: {$ref: "#/$defs/case/properties/export_points"}
      threads: {$ref: "#/$defs/case/properties/threads"}
      overlay: {$ref: "#/$defs/case/properties/overlay"}
      snapshots: {$ref: "#/$defs/case/properties/snapshots"}

$defs:
  region:
    description: a rectangle [x, y, w, h] or a polygon [[x, y], [x, y], [x, y], ...], in pixels
    anyOf:
      - {type: array, items: {type: number}, minItems: 4, maxItems: 4}
      - {type: array, items: {$ref: "#/$defs/point"}, minItems: 3}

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
        enum: [dead_trout, brittle_star, hydra, soft_arm, stereo_arm, swimmers]
        description: synthetic case study generator (sss.synth)
      seed: {type: integer, default: 0, description: generator seed}
      n_frames:
        type: [integer, "null"]
        minimum: 2
        default: null
        description: frames to generate (null - the paper's length)
      quick: {type: boolean, default: false, description: "the generator's small, fast version"}
      video: {type: string, description: "path to a video, image folder or TIFF (relative paths - working directory, then next to the Snakefile)"}
      input: {type: string, description: "optional CSV frame,u of a binary input (memory task on your own data)"}
      sensors: {type: string, description: "optional CSV frame,s0,s1,... of sensor signals (baseline and NMSE)"}
      origin: {type: string, description: "where to get the video when it is missing (repository, path, commit): the error says so"}
    oneOf:
      - required: [synth]
      - required: [video]

  skeletonize:
    type: object
    additionalProperties: false
    description: >
      overrides of sss.params.SkeletonParams (a synthetic case starts from its generator's
      suggested parameters in meta.json; a video starts from the library defaults)
    properties:
      arms: {type: integer, minimum: 1}
      basal: {anyOf: [{$ref: "#/$defs/point"}, {type: "null"}]}
      tips: {anyOf: [{type: array, items: {$ref: "#/$defs/point"}, minItems: 1}, {type: "null"}]}
      basal_mode: {type: string, enum: [auto, end, max-distance, fixed-row, fixed-column, track]}
      basal_track: {type: [string, "null"]}
      track_point: {type: [string, "null"], minLength: 1}
      track_min_confidence: {type: number, minimum: 0, maximum: 1}
      threshold: {anyOf: [{type: number, minimum: 0, maximum: 255}, {type: string, enum: [auto, otsu, triangle, hysteresis, adaptive]}]}
      noise_sigmas: {type: number, exclusiveMinimum: 0, maximum: 50}
      adaptive_block: {type: integer, minimum: 3, maximum: 1001}
      presmooth: {type: number, minimum: 0, maximum: 20}
      polarity: {type: string, enum: [auto, dark, bright]}
      background: {type: string, description: "none, median, mog2, temporal (the floor as a brightness percentile over time: animals that rest stay in the picture), light (the floor's uneven light alone: a wide spatial median of the median frame) or the path of a background image"}
      colour_range: {anyOf: [{$ref: "#/$defs/hsv_range"}, {type: "null"}]}
      remove_colour: {anyOf: [{$ref: "#/$defs/hsv_range"}, {type: "null"}]}
      include: {anyOf: [{type: array, items: {$ref: "#/$defs/region"}}, {type: "null"}]}
      exclude: {anyOf: [{type: array, items: {$ref: "#/$defs/region"}}, {type: "null"}]}
      opening: {type: integer, minimum: 0, maximum: 201}
      closing: {type: integer, minimum: 0, maximum: 201}
      masks: {type: [string, "null"]}
      alpha: {type: number, exclusiveMinimum: 0, maximum: 10}
      delta: {type: number, exclusiveMinimum: 0, maximum: 10}
      smooth: {type: integer, minimum: 0, maximum: 1000}
      smooth_ends: {type: string, enum: [reflect, clamp]}
      n_points: {type: integer, minimum: 2, maximum: 100000}
      epsilon: {type: number, exclusiveMinimum: 0, maximum: 10000}
      frames: {anyOf: [{type: array, items: {type: [integer, "null"]}, minItems: 2, maxItems: 2}, {type: "null"}]}
      roi: {anyOf: [{type: array, items: {type: integer}, minItems: 4, maxItems: 4}, {type: "null"}]}
      channel: {type: string, enum: [auto, gray, blue, green, red]}
      min_area: {type: integer, minimum: 1, maximum: 100000000}
      max_length_change: {type: number, exclusiveMinimum: 0, maximum: 10}
      max_area_change: {type: number, exclusiveMinimum: 0, maximum: 100}
      max_extension: {type: number, exclusiveMinimum: 0, maximum: 10}
      max_tip_jump: {type: [number, "null"], exclusiveMinimum: 0, maximum: 10000}
      max_hole_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      stop_distance: {type: number, exclusiveMinimum: 0, maximum: 100}
      fmm_order: {type: integer, enum: [1, 2]}
      refine_ends: {type: boolean}
      animals: {anyOf: [{type: integer, minimum: 1, maximum: 1000}, {type: string, enum: [auto]}],
                description: "animals in the frame (each with `arms` curves); 1 when left out in a workflow case; auto counts them when the case runs (sss skeletonize's default; the workflow plans each animal's jobs after the count)"}
      arena: {type: string, enum: [auto, find, none],
              description: "the dish, wells or tank: auto (found for several animals), find (always), none"}
      faint_ends: {type: string,
                   description: "the tail's faint end traced against the floor: auto (when threshold auto finds faint body), floor (always), off, or an image of the empty floor"}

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

  hsv_range:
    type: object
    additionalProperties: false
    required: [lower, upper]
    properties:
      lower: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
      upper: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
      split: {type: array, items: {type: string}, minItems: 2, maxItems: 2, description: "one drawn line through the hub holds two curves: their names (longer part first)"}

  agreement:
    type: object
    additionalProperties: false
    required: [colours]
    description: >
      compare the skeleton with curves drawn over the frames, by colour (sss.cases.drawn.DrawnSpec;
      results/<case>/agreement.csv, figure agreement); e.g. the authors' skeletons in the paper's GIFs
    properties:
      colours:
        type: object
        minProperties: 1
        additionalProperties: {$ref: "#/$defs/hsv_range"}
        description: "one entry per drawn colour: name -> {lower: [h, s, v], upper: [h, s, v]} (OpenCV HSV, H 0-179; lower H > upper H wraps round red)"
      drawn_roi: {anyOf: [{type: array, items: {type: integer}, minItems: 4, maxItems: 4}, {type: "null"}], description: "[x, y, w, h] frame region holding the drawing, the size of skeletonize.roi (null - that roi)"}
      reference_roi: {anyOf: [{type: array, items: {type: integer}, minItems: 4, maxItems: 4}, {type: "null"}], description: "[x, y, w, h] region with the same picture undrawn (pixels unchanged from it are not drawing)"}
      start: {anyOf: [{type: string, enum: [hub]}, {$ref: "#/$defs/point"}], description: "order of each drawn curve: from the hub where the curves meet, or from the end nearest a first-frame point [x, y]"}
      blur: {type: integer, minimum: 1, description: "box filter undoing the GIF dithering, px"}
      bridge: {type: integer, minimum: 0, description: "closes gaps of about 2 x bridge px in a drawn line"}
      min_change: {type: number, minimum: 0, description: "with reference_roi: smallest colour change of a drawn pixel (sum over B, G, R)"}
      min_pixels: {type: integer, minimum: 1}
      notes: {type: array, items: {type: string}, description: "the case's reading of where the curves differ and which is right (from looking at the frames), copied into agreement.md"}
      stem: {type: string, description: "with start hub: the drawn curve all curves share from the basal point to the hub (drawn over by the last colour); put in front of every other curve"}

  case:
    type: object
    additionalProperties: false
    required: [source]
    properties:
      source: {$ref: "#/$defs/source"}
      skeletonize: {$ref: "#/$defs/skeletonize", default: {}}
      corrections:
        description: >
          the user's corrections of the skeleton (the guide: how-to, corrections and review): the path of a YAML file
          (the skeleton reruns when it changes), or the entries inline - a list of flip: [a, b]
          (swap head and tail on frames a..b, one arm), restart: {frame: N, basal: [x, y],
          tips: [[x, y], ...]} (track on from these points from frame N), drop: [a, b] (frames a..b
          flagged dropped_by_user), each with animal: k in a case of several animals (flip and drop
          only); results/<case>/review/corrections.yaml proposes them
        anyOf:
          - {type: string}
          - {type: array, items: {type: object, minProperties: 1, maxProperties: 2}}
          - {type: object}
          - {type: "null"}
      threads:
        type: integer
        minimum: 1
        default: 1
        description: >
          processes skeletonizing this case (a long video is cut into consecutive chunks tracked in
          parallel, arm identity matched at the joins; sss.run.skeletonize_video workers)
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
        items: {type: string, enum: [fig1, fig2a, fig2b, body, fig3, fig4, 3d, generic, agreement, kinematics, arms]}
        default: [generic]
        description: >
          figures made for this case (fig1..fig4 - the paper's; body - snapshots and dynamics of one
          body; 3d - two-camera cases; generic - coordinates, curvature kymograph, quality)
      export:
        type: array
        items: {type: string, enum: [dlc, sleap, nwb, movement]}
        default: []
        description: >
          exports of the skeleton into results/<case>/export/ (sss.io.export; docs/formats.md, Exports):
          dlc (DeepLabCut CSV + HDF5), sleap (analysis HDF5), nwb (ndx-pose), movement (netCDF)
      export_points:
        type: [integer, "null"]
        minimum: 2
        default: 20
        description: keypoints per curve in the exports, equally spaced basal to tip (null - all)
      overlay:
        type: object
        additionalProperties: false
        default: {}
        properties:
          max_frames: {type: [integer, "null"], minimum: 1, default: null, description: "first frames drawn (null - all)"}
          scale: {type: integer, minimum: 1, default: 1, description: "upscaling of the overlay video"}
      agreement: {$ref: "#/$defs/agreement"}
      snapshots:
        type: integer
        minimum: 1
        default: 6
        description: number of snapshot frames shown in the case's figures

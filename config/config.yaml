# SSS workflow configuration: one entry per case study under `cases:`.
# Every key and its default is in config/schema.yaml; an entry needs only what differs from the defaults.
# To add your own video: copy the `tierpsy_worm` entry, give it a new name, change `source.video`,
# and set the first-frame points under `skeletonize` (basal: [x, y], tips: [[x, y], ...]) or leave
# them out for the automatic start. `snakemake --cores 2` then makes its figures and overlay video.

results: results            # output directory (relative to the working directory)
figure_formats: [pdf, png]  # every figure is written in each of these formats

# Table 1 (this pipeline against scikit-image skeletonize + skan longest path) is measured on the
# synthetic cases with a single arm and ground truth.
table1_cases: [dead_trout, hydra, soft_arm]

# Many videos (docs/formats.md, "Sample sheets"): a TSV sheet with one row per video, and/or a glob
# making one case per file; both use the defaults: block. results/summary.csv has one row per video.
# samples: config/samples.tsv   # columns name, video, and any skeletonize key (basal_x/basal_y), export
# videos: data/raw/*.avi        # one case per file, named after the file
# defaults:
#   skeletonize: {threshold: otsu}
#   figures: [generic]
#   export: [dlc, nwb]          # also sleap, movement; into results/<case>/export/ (export_points: 20)

cases:
  dead_trout:                 # Fig. 2A: a passive fish body behind a D-shaped cylinder, 178 frames
    source:
      synth: dead_trout       # generator in sss.synth (writes video, ground truth, meta.json)
      seed: 0                 # generator seed: the same seed gives identical files
    # skeletonize: {}         # overrides of the generator's suggested parameters (meta.json); the
                              # trout follows its hand-annotated head track (basal_mode: track)
    figures: [fig2a, generic] # Fig. 2A plus the generic figures (coordinates, kymograph, quality)

  brittle_star:               # Fig. 1 and Fig. 2B: five arms, 843 frames, leading arm switches ~ frame 500
    source: {synth: brittle_star, seed: 0}
    skeletonize:
      arms: 5                 # five skeletal curves
    figures: [fig1, fig2b, generic]

  hydra:                      # semi-transparent body with a fixed foot row
    source: {synth: hydra, seed: 0}
    skeletonize:
      max_length_change: 0.5  # the hydra contracts to half its length within seconds: not an error
      epsilon: 30.0           # its tip moves fast while it elongates (search radius, px)
    figures: [body, generic]  # snapshots with skeletons, dynamics

  soft_arm:                   # Fig. 3 and Fig. 4: silicone arm driven by a servo, 28,600 frames
    source: {synth: soft_arm, seed: 0}
    skeletonize:
      n_points: 10010         # N_dim of the paper: 10,010 points -> 10,000 tangent vectors (k = 10)
    threads: 2                # skeletonize in two parallel chunks (28,600 frames)
    temp_skeleton: true       # the full skeleton (2.3 GB) is deleted once features are extracted
    browse_points: 1000       # points per curve of the kept, downsampled skeleton_browse.npz
    memory:                   # short-term memory task and sensor reconstruction (defaults: the paper's)
      tau_state: 11           # input switches every 11 frames; the state is sampled once per step
      sizes: [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]   # N_select
      trials: 10              # random subsets per N_select
      delays: 30              # MI_n for n = 0..30
      washout: 100            # steps discarded before training
      n_train: 1250
      n_eval: 1250
      seed: 0                 # seeds the subsets and the bias estimate
    overlay: {max_frames: 1100}   # overlay video of the first 100 input steps only
    figures: [fig3, fig4, generic]

  stereo_arm:                 # appendix: the arm seen by a front and a side camera -> 3D skeleton
    source: {synth: stereo_arm, seed: 0}
    figures: [3d, generic]   # 3D curves and coordinates over time

  swimmers:                   # several animals: three tapered bodies, two cross (100 frames, ground truth)
    source: {synth: swimmers, seed: 0}
    skeletonize:
      animals: 3              # skeletonized together (identities over time, animals_touch where they
                              # touch); each animal is then a case of its own: results/swimmers/animal1/ ..
                              # (auto: counted when it runs, each animal's jobs planned after the count)
    figures: [generic]        # per animal: results/figures/generic_swimmers/animal1.png ..
    export: [dlc]             # one file, the animals as individuals

  tierpsy_worm:               # a real C. elegans recording (MIT, ver228/tierpsy-tracker; data/tierpsy/LICENSE)
    source:
      video: data/tierpsy/test.avi   # any video OpenCV reads, an image folder or a multi-page TIFF
    skeletonize:
      threshold: triangle     # Otsu splits the worm's own grey levels; triangle keeps the whole worm
      # basal: [x, y]         # first-frame head point; left out: automatic start (both ends of the
      # tips: [[x, y]]        # longest path through the body, the thicker end taken as basal)
    overlay: {scale: 4}
    figures: [generic]

  paper_dead_trout:           # the paper's own Fig. 2A recording with the authors' centreline drawn in green
    source:                   # (MIT, katsuma-inoue/soft_skeleton_solver; data/inoue/README.md, LICENSE)
      video: data/inoue/dead_trout.gif
      origin: katsuma-inoue/soft_skeleton_solver, path assets/dead_trout.gif, commit bd66112106bff9b3149825379c486004c92eb965
    skeletonize:
      roi: [0, 130, 480, 225] # the water tank between the black frame bars (all coordinates below: ROI)
      remove_colour: {lower: [40, 80, 60], upper: [85, 255, 255]}   # the drawn green line, inpainted
      exclude: [[0, 0, 125, 225]]   # the rod, the D-shaped cylinder and its near wake (cuts the head by
                              # up to 15 px in frames 114-126, where it swims into the wake)
      polarity: dark          # a dark fish on bright water
      # basal: automatic start (the thicker end of the longest path: the head), no annotated track
    agreement:                # against the drawn green centreline (docs/paper_cases.md)
      colours:
        green: {lower: [45, 120, 100], upper: [75, 255, 255]}
      start: [240, 125]       # the head end of the drawn line in the first frame (ROI px)
      notes:                  # what the worst frames show (drawn and looked at; docs/paper_cases.md)
        - "The tail, in every frame: ours stops about 32 px before their tail end. Their opaque 3 px green line covers the thin caudal peduncle and fin in this GIF; inpainted, those pixels are white water, so our curve ends where the dark body still visible ends. Theirs is right about the fish (its grey fin shows beyond their line's end, e.g. frame 60); the information is gone from this file."
        - "Frames 137-150: the fish folds into a C (frame 137, flagged folded); after the restart the tracker decides the orientation over the next frames (orientation_unsure 138-144, then area_change while the fish unfolds) and frames 151-170 are ok the right way round: no ok frame has its ends swapped."
        - "Frames 114-126: the head in the cylinder's wake. The exclude region (x < 125) that keeps the wake out cuts up to 15 px off the head. Theirs is right."
    figures: [fig2a, kinematics, agreement, generic]

  paper_hydra:                # the paper's hydra (Supplementary Video S5), the authors' curves on the right half
    source:                   # (MIT, katsuma-inoue/soft_skeleton_solver; data/inoue/README.md, LICENSE)
      video: data/inoue/hydra.gif
      origin: katsuma-inoue/soft_skeleton_solver, path assets/hydra.gif, commit bd66112106bff9b3149825379c486004c92eb965
    skeletonize:
      roi: [0, 0, 480, 480]   # the left half: the recording as it was
      exclude: [[0, 0, 230, 50], [360, 0, 120, 45], [20, 450, 70, 30],   # caption, clock, scale bar,
                [0, 50, 8, 30], [0, 372, 32, 68]]   # and the dish's bright rim in two corners
      presmooth: 1.5          # the GIF dithers the faint tentacles into dots: blur them back together
      threshold: 12           # a bright body on black (hysteresis stops at the tentacles' contrast)
      polarity: bright
      arms: 6                 # the six tentacles the authors drew (a short seventh one they left out)
      basal_mode: max-distance  # eq. A1-A2, as the authors: their curves all start at the body column's
      basal: [278, 361]       # deepest point and share the way up through the hypostome
      tips: [[305, 55], [175, 120], [190, 134], [138, 183], [53, 217], [33, 282]]   # frame 0, by eye
      epsilon: 14.0           # search radius: two tentacle tips come within 19 px (a larger one puts
                              # two arms on one tentacle in frame 0)
      max_tip_jump: 30.0      # the GIF shows each picture 4 times, so a tip moves up to ~29 px at once
    agreement:                # against the authors' coloured curves (docs/paper_cases.md)
      drawn_roi: [480, 0, 480, 480]
      reference_roi: [0, 0, 480, 480]
      colours:
        blue:   {lower: [92, 100, 60],  upper: [110, 255, 255]}
        orange: {lower: [10, 150, 60],  upper: [24, 255, 255]}
        green:  {lower: [45, 90, 60],   upper: [80, 255, 255]}
        red:    {lower: [170, 141, 60], upper: [8, 255, 255]}
        purple: {lower: [120, 40, 60],  upper: [155, 255, 255]}
        brown:  {lower: [170, 40, 60],  upper: [14, 140, 255], split: [brown, stem]}
      stem: stem              # the shared stretch from the basal point to the hypostome, drawn over in brown
      notes:                  # what the worst frames show (drawn and looked at; docs/paper_cases.md)
        - "The basal point is the same: the authors' curves all start at the body column's deepest point (eq. A1) and share the way up through the hypostome; their brown line, drawn last, covers that stem. Their 'curve into the body column' is this stem, not a seventh arm. Ours (max-distance) lies 2-3 px from its end."
        - "Where two tentacles touch or run side by side, one of our arms can end on the other's tip or lie along its tentacle: frames 196-199 (red and purple tips meet), 237-335 (orange beside green), 108-131, 200-255 and 345-347 (red along purple). The tracker flags those arms (arms_share_tip, arms_share_path) instead of passing them, and once the tentacles part each arm is searched for again and found on its own tip (sss.track.recovery): in frames 280-299 arm 6 is on its own brown tentacle (ok, under 2 px from theirs)."
        - "In 20 frames (40-43, 96-99, 260-263, 272-275, 336-339) their stem is read short: its faint brown end over the bright body is lost, so their curves start up to 60 px above ours; the drawn line does reach our basal point there (ours is right). In 12 frames (0-3, 16-19, 68-71) the stem is not found and those frames are not compared."
        - "touches_border (114 arm-frames, e.g. 160-179 and 300-399; only the arm whose curve reaches the edge): the lowest tentacle reaches the left edge of the recording; it may go on beyond the picture, and theirs ends there too."
    figures: [arms, agreement, generic]

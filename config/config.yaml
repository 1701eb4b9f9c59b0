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

  tierpsy_worm:               # a real C. elegans recording (MIT, ver228/tierpsy-tracker; data/tierpsy/LICENSE)
    source:
      video: data/tierpsy/test.avi   # any video OpenCV reads, an image folder or a multi-page TIFF
    skeletonize:
      threshold: triangle     # Otsu splits the worm's own grey levels; triangle keeps the whole worm
      # basal: [x, y]         # first-frame head point; left out: automatic start (both ends of the
      # tips: [[x, y]]        # longest path through the body, the thicker end taken as basal)
    overlay: {scale: 4}
    figures: [generic]

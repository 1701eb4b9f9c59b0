# Tiny end-to-end configuration for tests/test_workflow.py: every case's chain on quick synthetic data
# plus the vendored real video. `results` is set by the test (--config results=...).
results: results_tiny
table1_cases: [dead_trout]
cases:
  dead_trout:
    source: {synth: dead_trout, quick: true, n_frames: 40}
    figures: [fig2a, generic]
    snapshots: 3
  brittle_star:
    source: {synth: brittle_star, quick: true, n_frames: 60}
    skeletonize: {arms: 5}
    figures: [fig1, fig2b]
    snapshots: 3
  hydra:
    source: {synth: hydra, quick: true, n_frames: 40}
    figures: [body]
    snapshots: 3
  soft_arm:
    source: {synth: soft_arm, quick: true, n_frames: 550}     # 50 input steps of 11 frames
    skeletonize: {n_points: 210}
    temp_skeleton: true
    browse_points: 50
    memory: {sizes: [1, 5, 20], trials: 2, delays: 4, washout: 4, n_train: 23, n_eval: 23, n_jobs: 1,
             example_n_select: 5}
    overlay: {max_frames: 30}
    figures: [fig3, fig4]
  stereo_arm:
    source: {synth: stereo_arm, quick: true, n_frames: 30}
    figures: [3d]
  tierpsy_worm:
    source: {video: data/tierpsy/test.avi}
    skeletonize: {threshold: triangle, frames: [0, 60]}
    figures: [generic]
  swimmers:                  # three animals (the generator says so): figures and review per animal
    source: {synth: swimmers, quick: true, n_frames: 40}
    figures: [generic]
    export: [dlc]
    corrections: [{drop: [5, 6], animal: 3}]

$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  One row of a sample sheet (config/samples.tsv; config.yaml `samples:`), after its cells are read as
  YAML scalars or flow lists. Besides these columns a row may set any skeletonize key of
  config/schema.yaml (arms, threshold, frames as [start, stop], tips as [[x, y], ...], ...); those
  cells are checked against config/schema.yaml. Each row becomes one case, on top of `defaults:`.
type: object
required: [name, video]
properties:
  name:
    type: string
    pattern: "^[A-Za-z0-9_]+$"
    description: case name (letters, digits, _), unique across the sheet, `cases:` and a `videos:` glob
  video:
    type: string
    minLength: 1
    description: a video, image folder or TIFF (relative - working directory, then next to the Snakefile)
  basal_x: {type: number, description: "first-frame basal point x, px (with basal_y)"}
  basal_y: {type: number, description: "first-frame basal point y, px (with basal_x)"}
  export:
    type: array
    items: {type: string, enum: [dlc, sleap, nwb, movement]}
    description: "exports of this row's skeleton, e.g. [dlc, nwb] (replaces defaults: export)"
  figures:
    type: array
    items: {type: string}
    description: "figures of this row (replaces defaults: figures); checked against config/schema.yaml"
dependentRequired:
  basal_x: [basal_y]
  basal_y: [basal_x]

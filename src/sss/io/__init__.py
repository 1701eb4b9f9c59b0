"""Files in and out, at the edges of the library: frames in (:mod:`.video`), skeleton.npz and
frames.csv out (:mod:`.output`) and back in (:mod:`.skeleton_file`), annotated basal tracks in
(:mod:`.tracks`), exports to DeepLabCut, SLEAP, NWB and movement out (:mod:`.export`). The algorithms
never import it."""

# Include rectangles [x, y, w, h] (frame pixels of ../shared/realdata/zebrafish_dish, 1024x1024) per larva.
# Each contains that larva on all 98 frames (the bounding box of where it was darker than the static floor
# on any frame, plus 15 px) and no part of another larva on any frame. Numbering: by the head's x on
# frame 0 (larva1 leftmost). How: tests/data/real_references.md, section "zebrafish_dish".
larva1: {include: [[223, 715, 134, 105]]}
larva2: {include: [[413, 353, 169, 152]]}
larva3: {include: [[656, 519, 208, 169]]}

"""File formats: BVH and the joint-rotation JSON shared with the frontend."""

"""Property-based fuzzing of the parsers a user's upload reaches: BVH text and audio bytes."""

"""Text encoding with all-MiniLM-L6-v2 run by onnxruntime: sentence embeddings and word-aligned frame features."""

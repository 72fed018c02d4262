name: none              # no TensorBoard events (summary.json, config and checkpoints are still written)

# integration tests (CLI, node)

"""The hub and its tools: plan, serve, dispatch, record, replay, simulate, metrics, report."""

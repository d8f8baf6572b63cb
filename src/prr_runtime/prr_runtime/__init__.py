"""Node runtime of the prr graph: parameter declaration, QoS-aware publishers and subscriptions, the in-process bus, diagnostics, and the pure fault rules (sample gate, liveliness, source guard)."""

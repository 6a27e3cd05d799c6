"""Instruments to buses: the DBC, the codec, the bus factory, the publisher, the K3GN gateway."""

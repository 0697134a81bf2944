"""The step slots, in step order: the one list that decides the order of a step.

Every operator names one slot; each slot holds at most one operator of a scene."""

SOURCE_SLOTS = ("self_gravity", "point_mass", "indirect_term", "forces",
                "artificial_viscosity", "compression_work", "beta_cooling")
TRANSPORT_SLOTS = ("transport_r", "azimuthal_transport")
AFTER_SLOTS = ("wave_damping",)
SLOTS = SOURCE_SLOTS + TRANSPORT_SLOTS + AFTER_SLOTS

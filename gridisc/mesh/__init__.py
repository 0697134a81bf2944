"""The mesh: grids, the State, field specs and centrings, radial boundaries, the
equation of state."""

"""The engine: slots and the step order, the integrator and time step, the solver
contract and table, the simulation loop, restarts and the communicator."""

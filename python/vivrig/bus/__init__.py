"""vivrig on an EtherCAT bus: the rig file's `[backend]`, the SubDevice emulator that puts
the twin behind a real bus, the virtual link tests and rehearsals use, and the run's bus
path (docs/bus.md)."""

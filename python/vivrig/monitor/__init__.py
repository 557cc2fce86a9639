"""The live monitor: a run's motion, forces and supervisor in a browser while the run goes
(docs/monitor.md). Fed by a sink of the run, never by the control loop."""

"""Host-only tools: the simulated world, sonar and vehicle, the SIL orchestrator, benchmarks."""

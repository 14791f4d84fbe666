"""The amb-hil command: design, offline simulation, graph runs, recording, reports."""

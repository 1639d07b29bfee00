"""The mission state machine: plan -> connect -> preflight -> takeoff -> navigate -> land."""

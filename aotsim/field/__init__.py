"""The field answer: ΔWOB from a run, per steel–fluid–rock combination, with its band,
its flags, sweeps of the tool's settings and the runner that executes the runs."""

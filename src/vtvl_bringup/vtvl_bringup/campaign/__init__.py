"""In-process runs and campaigns: the runner, navigation and controller campaigns, replay evaluation."""

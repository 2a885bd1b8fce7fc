"""skyloc.mission: the localization protocols, their range sources, results and campaigns."""

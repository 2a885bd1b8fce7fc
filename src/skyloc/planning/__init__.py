"""skyloc.planning: the pure planners (paths, designs, independent checkers, sorties); their registry is workflows/."""

"""Pictures for people: floor plans, maps, profiles. Matplotlib with the Agg backend."""

import matplotlib

matplotlib.use("Agg")

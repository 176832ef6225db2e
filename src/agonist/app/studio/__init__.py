"""agonist studio: the arm live in the browser (the ``studio`` extra: viser)."""

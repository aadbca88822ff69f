"""Figures, each a :class:`matplotlib.figure.Figure` built without pyplot: drawing one selects no backend
and registers nothing in pyplot's global figure list, so importing or using this package leaves a
notebook's or an application's matplotlib state as it was.
"""

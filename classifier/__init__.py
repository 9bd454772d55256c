"""Sitting/standing classification from 3D poses: view-invariant features, k-NN, temporal
stability (live and offline, with a hold on tracking glitches and a movement-based live
switch), and the thesis' evaluation (F1, switch delays from the labelled and from the body's
movement middle, spurious changes).
"""

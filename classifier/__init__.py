"""Sitting/standing classification from 3D poses: view-invariant features, k-NN, temporal
stability (live and offline), and the thesis' evaluation (F1, switch delays, spurious changes).
"""

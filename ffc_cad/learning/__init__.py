"""Learning: the BoF codebook, the k-NN feature classifier and its model files (no CAD kernel)."""

from ffc_cad.learning.bof import BagOfFeatures
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.modelio import load_model, save_model

__all__ = ["BagOfFeatures", "FeatureClassifier", "load_model", "save_model"]

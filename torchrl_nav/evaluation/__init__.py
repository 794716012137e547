"""From a trained run to numbers: evaluation episodes, scoring a run, tournaments of several policies,
exporting a run as a pretrained policy."""

"""The study: a second, larger configuration of the same pipeline in study/, generated from the default's."""

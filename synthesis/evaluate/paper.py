"""The paper's published numbers (Mariooryad & Busso 2012, IEMOCAP), shown beside every reproduction.

Values are (mean, std) over test utterances, averaged over the ten speakers; None where the paper
prints "-".
"""

TABLE1 = {
    "separate": {"n_parameters": 1042, "states": "- / 6 / 12", "cca_he": (0.84, 0.120), "cca_h": (0.78, 0.148),
                 "cca_e": (0.79, 0.131), "cca_hs": (0.93, 0.059), "cca_es": (0.91, 0.074)},
    "jdbn1": {"n_parameters": 2664, "states": "- / 8 / 10", "cca_he": (0.84, 0.119), "cca_h": (0.77, 0.151),
              "cca_e": (0.77, 0.132), "cca_hs": (0.91, 0.067), "cca_es": (0.86, 0.108)},
    "jdbn2": {"n_parameters": 1077, "states": "14 / - / -", "cca_he": (0.84, 0.119), "cca_h": (0.78, 0.145),
              "cca_e": (0.79, 0.129), "cca_hs": (0.93, 0.060), "cca_es": (0.90, 0.076)},
    "jdbn3": {"n_parameters": 1115, "states": "12 / - / -", "cca_he": (0.85, 0.118), "cca_h": (0.79, 0.142),
              "cca_e": (0.79, 0.128), "cca_hs": (0.93, 0.093), "cca_es": (0.89, 0.082)},
    "original": {"n_parameters": None, "states": "-", "cca_he": (0.89, 0.086), "cca_h": None, "cca_e": None,
                 "cca_hs": (0.78, 0.130), "cca_es": (0.71, 0.164)},
}

TABLE2 = {  # seconds: inference per utterance, learning per speaker model
    "separate_head": (0.044, 3120.34),
    "separate_eyebrow": (0.082, 6229.56),
    "jdbn1": (1.124, 63407.71),
    "jdbn2": (0.102, 10957.38),
    "jdbn3": (0.086, 6721.83),
}

TABLE3 = {
    "separate": {"cca_he": (0.84, 0.119), "cca_h": (0.78, 0.145), "cca_e": (0.79, 0.128), "cca_hs": (0.93, 0.061),
                 "cca_es": (0.91, 0.072)},
    "jdbn1": {"cca_he": (0.84, 0.121), "cca_h": (0.77, 0.149), "cca_e": (0.77, 0.130), "cca_hs": (0.90, 0.070),
              "cca_es": (0.86, 0.109)},
    "jdbn2": {"cca_he": (0.84, 0.119), "cca_h": (0.78, 0.147), "cca_e": (0.79, 0.130), "cca_hs": (0.93, 0.061),
              "cca_es": (0.90, 0.075)},
    "jdbn3": {"cca_he": (0.84, 0.118), "cca_h": (0.78, 0.150), "cca_e": (0.79, 0.129), "cca_hs": (0.93, 0.062),
              "cca_es": (0.90, 0.079)},
    "original": TABLE1["original"],
}

# Fig. 6's optima (Section VI-A), chosen by CCA_he on the actress of session 1.
FIG6_OPTIMA = {"separate": {"n_head": 6, "n_eyebrow": 12}, "jdbn1": {"n_head": 8, "n_eyebrow": 10},
               "jdbn2": {"n_states": 14}, "jdbn3": {"n_states": 12}}

MODEL_LABELS = {"separate": "Separate DBNs", "jdbn1": "jDBN-1", "jdbn2": "jDBN-2", "jdbn3": "jDBN-3",
                "original": "Original", "separate_head": "Separate DBNs (Head)",
                "separate_eyebrow": "Separate DBNs (Eyebrow)"}

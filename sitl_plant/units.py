"""Unit conversions between the Stevens & Lewis English units and SI.

Factors from the F-16 model specification (exact definitions where they exist).
"""

import math

FT_TO_M = 0.3048
LBF_TO_N = 4.4482216152605
SLUG_TO_KG = 14.5939029372
SLUG_FT2_TO_KG_M2 = 1.3558179483
SLUG_FT3_TO_KG_M3 = 515.378818
PSF_TO_PA = 47.880258889
RANKINE_TO_K = 5.0 / 9.0
LBM_TO_KG = 0.45359237
DEG_TO_RAD = math.pi / 180.0
RAD_TO_DEG = 180.0 / math.pi
#: The book's code converts with RTOD = 57.29578 (not 180/pi); used where a formula
#: is written in the book's degrees, e.g. the beta term of C_Z.
BOOK_RAD_TO_DEG = 57.29578

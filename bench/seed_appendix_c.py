#!/usr/bin/env python3
"""A faithful port of the seed report's Appendix C script, used only as a speed
baseline for `imucal calibrate` (bench/run.sh).

Kept as in the report: pandas.read_csv(sep=" ", header=0, skiprows=12, usecols=...),
the Z-score filter with numpy mean/std, every file read twice (once for the
accelerometer, once for the gyroscope) and three times for the non-orthogonality
step, the run-to-run tables, and the printed output.
Changed, because they need a person or a display: the matplotlib figures and the
input() prompt (the run to report is argv[2], default 2); the Windows Desktop path
(the folder is argv[1]); and os.listdir is sorted, since an unsorted listing is the
very flaw the seed suffers from and would pair the wrong files.
Added: with argv[3], the per-run results are also written there as JSON, for
tests/cli/seed_script_test.cc to compare with `imucal calibrate --mode seed`; and
for other export layouts (bench/layouts.sh), IMUCAL_SEED_SEP and IMUCAL_SEED_SKIPROWS
give read_csv's sep and skiprows, the columns then chosen by name.
"""
import json
import os
import sys
import warnings

warnings.simplefilter(action='ignore', category=FutureWarning)

import numpy as np
import pandas as pd
import scipy.constants as sc
from math import sin
from math import radians

lat = 52.239
bd = sys.argv[1]
os.chdir(bd)
entries = sorted(e for e in os.listdir(bd) if e.endswith('.txt'))
USECOLS = [0, 1, 2, 3, 4, 8, 9, 10, 14, 15, 16]


def detect_and_remove_outliers(data, threshold=2.5):
    mean = np.mean(data)
    std = np.std(data)
    z_scores = (data - mean) / std
    outliers = np.abs(z_scores) > threshold
    cleaned_data = data[~outliers]
    return cleaned_data


SEP = os.environ.get("IMUCAL_SEED_SEP")
SKIPROWS = int(os.environ.get("IMUCAL_SEED_SKIPROWS", "12"))
NAMES = {"Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z"}


def read(name):
    if SEP is None:
        return pd.read_csv(name, sep=" ", header=0, skiprows=12, usecols=USECOLS)
    return pd.read_csv(name, sep=SEP, header=0, skiprows=SKIPROWS, usecols=lambda c: c in NAMES)


def filtered_mean(name, column):
    df = read(name)
    df[column] = detect_and_remove_outliers(df[column])
    return df[column].mean()


earth = 2 * (15.04 / 3600) * sin(radians(lat))
bias_error_list_acc, scale_error_list_acc = [], []
bias_error_list_gyro, scale_error_list_gyro = [], []
for i in range(0, len(entries), 6):
    acc_bias, acc_scale, gyr_bias, gyr_scale = {}, {}, {}, {}
    for offset, axis in ((0, "Z"), (2, "Y"), (4, "X")):
        up = filtered_mean(entries[i + offset], "Acc_" + axis)
        down = filtered_mean(entries[i + offset + 1], "Acc_" + axis)
        acc_bias[axis] = (up + down) / 2
        acc_scale[axis] = (up - down - 2 * sc.g) / (2 * sc.g)
    for offset, axis in ((0, "Z"), (2, "Y"), (4, "X")):
        up = filtered_mean(entries[i + offset], "Gyr_" + axis)
        down = filtered_mean(entries[i + offset + 1], "Gyr_" + axis)
        gyr_bias[axis] = (up + down) / 2
        gyr_scale[axis] = (up - down - earth) / earth
    index = ["X", "Y", "Z"]
    bias_error_list_acc.append(pd.Series(data=[acc_bias[a] for a in index], index=index))
    scale_error_list_acc.append(pd.Series(data=[acc_scale[a] for a in index], index=index))
    bias_error_list_gyro.append(pd.Series(data=[gyr_bias[a] for a in index], index=index))
    scale_error_list_gyro.append(pd.Series(data=[gyr_scale[a] for a in index], index=index))

print("bias error Accelerometer")
print(bias_error_list_acc)
print("scale factor error Accelerometer")
print(scale_error_list_acc)
print("bias error Gyroscope")
print(bias_error_list_gyro)
print("scale factor error Gyroscope")
print(scale_error_list_gyro)

n = len(bias_error_list_acc)
tables = {name: pd.DataFrame(columns=["X", "Y", "Z"], index=range(1, n))
          for name in ("bias_acc", "bias_gyro", "scale_acc", "scale_gyro")}
for i in range(n - 1):
    for j in range(3):
        tables["bias_acc"].iloc[i, j] = bias_error_list_acc[i + 1][j] - bias_error_list_acc[i][j]
        tables["bias_gyro"].iloc[i, j] = bias_error_list_gyro[i + 1][j] - bias_error_list_gyro[i][j]
        tables["scale_acc"].iloc[i, j] = scale_error_list_acc[i + 1][j] - scale_error_list_acc[i][j]
        tables["scale_gyro"].iloc[i, j] = scale_error_list_gyro[i + 1][j] - scale_error_list_gyro[i][j]
for name, table in tables.items():
    print(name)
    print(table)


def calc_non_orthogonality_matrix(measurements):
    x, y, z = measurements
    d = (x**2 + y**2 + z**2 - x*y - x*z - y*z) / 2
    return [[d, (y*z - x**2) / 2, (x*z - y**2) / 2],
            [(y*z - x**2) / 2, d, (x*y - z**2) / 2],
            [(x*z - y**2) / 2, (x*y - z**2) / 2, d]]


x = int(sys.argv[2]) if len(sys.argv) > 2 else 2
i = (x - 1) * 6
df1, df2, df3 = read(entries[i]), read(entries[i + 2]), read(entries[i + 4])
print(calc_non_orthogonality_matrix([df3["Gyr_X"].mean(), df2["Gyr_Y"].mean(), df1["Gyr_Z"].mean()]))
print(calc_non_orthogonality_matrix([df3["Acc_X"].mean(), df2["Acc_Y"].mean(), df1["Acc_Z"].mean()]))
print(bias_error_list_gyro[x - 1])
print(scale_error_list_gyro[x - 1])
print(bias_error_list_acc[1])
print(scale_error_list_acc[1])

if len(sys.argv) > 3:
    with open(sys.argv[3], "w") as f:
        json.dump([{"accelerometer": {"bias": list(bias_error_list_acc[r]),
                                      "scale_factor": list(scale_error_list_acc[r])},
                    "gyroscope": {"bias": list(bias_error_list_gyro[r]),
                                  "scale_factor": list(scale_error_list_gyro[r])}}
                   for r in range(n)], f)

"""The embedded guide: the template dressed in a procedural fabric, rendered as target views from any camera.

Everything is a function of the surface point (a cylindrical chart around the garment's vertical axis, and the
distance to each labelled opening), so every view agrees with every other by construction and the Gaussians can
reproduce them. Colour follows the spec's colours, texture its material, the print its pattern, and the relief
(folds, pleats, seams, hems, cuffs, pockets, buttons, waistbands, collars, hoods ...) its details.
"""

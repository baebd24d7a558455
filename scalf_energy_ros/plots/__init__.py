"""Figures (matplotlib, headless Agg backend) for reports and studies."""
import matplotlib

matplotlib.use("Agg")

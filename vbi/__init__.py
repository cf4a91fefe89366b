"""vbi: vehicle-bridge interaction dynamics."""

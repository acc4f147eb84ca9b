V-data 2 {
	image: imag {
				repn: bit
		voxel: bzip2
	}
}

cŒ
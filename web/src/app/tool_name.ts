// The app's tools: looking around, the garment skeleton's joints, painting loading regions, girths.
export type ToolName = 'view' | 'skeleton' | 'paint' | 'girth';
